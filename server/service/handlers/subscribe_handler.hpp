#pragma once
// Subscribe: the client gets every utterance's events from now on (and, with `words`, one
// per word). Displays may subscribe, but events only ever go to control clients.
#include "server/service/request_handler.hpp"

namespace avspeech {

class SubscribeHandler final : public RequestHandler {
 public:
  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kSubscribe}; }
  Permission permission() const override { return Permission::anyone; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;
};

}  // namespace avspeech
