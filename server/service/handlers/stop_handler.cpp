#include "server/service/handlers/stop_handler.hpp"

namespace avspeech {

void StopHandler::handle(ServiceClient&, const v1::Request& request, Reply& reply) {
  if (const UtteranceId id = request.stop().utterance(); id != 0) queue_.stop(id);
  else queue_.stop_all();
  reply.done();
}

}  // namespace avspeech
