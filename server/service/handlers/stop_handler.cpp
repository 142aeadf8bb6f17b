#include "server/service/handlers/stop_handler.hpp"

namespace avspeech {

void StopHandler::handle(ServiceClient&, const v1::Request&, Reply& reply) {
  queue_.stop_all();
  reply.done();
}

}  // namespace avspeech
