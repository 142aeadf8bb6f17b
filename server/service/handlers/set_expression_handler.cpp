#include "server/service/handlers/set_expression_handler.hpp"

namespace avspeech {

void SetExpressionHandler::handle(ServiceClient&, const v1::Request& request, Reply& reply) {
  const v1::Expression& x = request.set_expression();
  if (!v1::Emotion_IsValid(x.emotion()) || x.intensity_percent() > 100)
    return reply.error(v1::ERROR_INVALID_ARGUMENT, "expression needs a known emotion and an intensity of 0..100");
  expression_.set(x, server_now());
  reply.done();
}

}  // namespace avspeech
