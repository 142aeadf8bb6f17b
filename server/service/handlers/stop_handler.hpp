#pragma once
// Stop: ends what plays and empties the queue (each utterance ends with CANCELLED), or, when
// it names one, that utterance alone.
#include "server/service/request_handler.hpp"
#include "server/service/speech_queue.hpp"

namespace avspeech {

class StopHandler final : public RequestHandler {
 public:
  explicit StopHandler(SpeechQueue& queue) : queue_(queue) {}

  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kStop}; }
  Permission permission() const override { return Permission::control; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  SpeechQueue& queue_;
};

}  // namespace avspeech
