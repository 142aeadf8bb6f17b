#pragma once
// Pause and Resume: the sink holds its position, or plays on from it (the audio clock's
// anchors tell the displays).
#include "common/speech_engine/audio/audio_sink.hpp"
#include "server/service/request_handler.hpp"

namespace avspeech {

class PauseResumeHandler final : public RequestHandler {
 public:
  explicit PauseResumeHandler(AudioSink& sink) : sink_(sink) {}

  std::vector<v1::Request::ActionCase> actions() const override {
    return {v1::Request::kPause, v1::Request::kResume};
  }
  Permission permission() const override { return Permission::control; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  AudioSink& sink_;
};

}  // namespace avspeech
