#pragma once
// Speak: a text (or SSML) into the speech queue, now, after what is queued, or at a given time.
#include <string>

#include "server/service/request_handler.hpp"
#include "server/service/speech_queue.hpp"

namespace avspeech {

class SpeakHandler final : public RequestHandler {
 public:
  // `default_voice`: for requests that name none (empty: eSpeak NG's); `max_text_bytes`: the
  // engine's limit, checked first so that a text too long is refused before anything else.
  SpeakHandler(SpeechQueue& queue, std::string default_voice, std::size_t max_text_bytes)
      : queue_(queue), default_voice_(std::move(default_voice)), max_text_bytes_(max_text_bytes) {}

  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kSpeak}; }
  Permission permission() const override { return Permission::control; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  SpeechQueue& queue_;
  std::string default_voice_;
  std::size_t max_text_bytes_;
};

}  // namespace avspeech
