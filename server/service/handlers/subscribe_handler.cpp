#include "server/service/handlers/subscribe_handler.hpp"

namespace avspeech {

void SubscribeHandler::handle(ServiceClient& client, const v1::Request& request, Reply& reply) {
  client.subscribed = true;
  client.word_events = request.subscribe().words();
  reply.done();
}

}  // namespace avspeech
