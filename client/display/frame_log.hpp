#pragma once
// --frame-log: one JSON line per frame (local time, estimated server time, utterance,
// audio position used, phoneme, viseme, the pose and whether it was a calibration flash),
// for measuring sync.
#include <cstdio>
#include <memory>
#include <string>

#include "client/core/frame_composer.hpp"

namespace avspeech {

class FrameLog {
 public:
  explicit FrameLog(const std::string& path);  // throws if it cannot create the file
  void write(LocalTime seen, const SpeechView& view, const Frame& frame, int sample_rate, bool flash);

 private:
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
};

}  // namespace avspeech
