#pragma once
// Calibrate: a track of clicks (ClickTrack) into the speech queue, played like speech, for
// measuring a display's latency by eye (docs/kiosk.md).
#include "common/log.hpp"
#include "common/speech_engine/playback/click_track.hpp"
#include "server/service/request_handler.hpp"
#include "server/service/speech_queue.hpp"

namespace avspeech {

class CalibrateHandler final : public RequestHandler {
 public:
  CalibrateHandler(SpeechQueue& queue, ClickTrackOptions clicks, Logger& log)
      : queue_(queue), clicks_(clicks), log_(log) {}

  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kCalibrate}; }
  Permission permission() const override { return Permission::calibration; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  SpeechQueue& queue_;
  ClickTrackOptions clicks_;
  Logger& log_;
};

}  // namespace avspeech
