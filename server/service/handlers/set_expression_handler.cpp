#include "server/service/handlers/set_expression_handler.hpp"

#include <cmath>

namespace avspeech {

void SetExpressionHandler::handle(ServiceClient&, const v1::Request& request, Reply& reply) {
  const v1::Expression& x = request.set_expression();
  if (!v1::Emotion_IsValid(x.emotion()) || x.intensity_percent() > 100)
    return reply.error(v1::ERROR_INVALID_ARGUMENT, "expression needs a known emotion and an intensity of 0..100");
  expression_.set(x, server_now());
  reply.done();
}

void LookHandler::handle(ServiceClient&, const v1::Request& request, Reply& reply) {
  const v1::Look& l = request.look();
  if (!(std::abs(l.yaw_deg()) <= 60 && std::abs(l.pitch_deg()) <= 40))
    return reply.error(v1::ERROR_INVALID_ARGUMENT, "look needs a yaw of -60..60 and a pitch of -40..40 degrees");
  look_.set(l, server_now());
  reply.done();
}

}  // namespace avspeech
