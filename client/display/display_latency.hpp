#pragma once
// How long after it is drawn a frame is seen (the display's own latency): each frame is drawn
// for that later instant. In calibration mode Up and Down move it in kStepMs steps, until the
// flash and the click coincide.
#include <cstdint>

#include "common/log.hpp"

namespace avspeech::display {

class DisplayLatency {
 public:
  static constexpr double kStepMs = 5;

  // `ms` < 0: one frame period (`frame_period_ms`), how late a frame drawn now is shown at
  // the next refresh.
  DisplayLatency(double ms, double frame_period_ms) : ms_(ms >= 0 ? ms : frame_period_ms) {}

  double ms() const { return ms_; }
  std::int64_t ns() const;
  // One step up (+1) or down (-1), never below 0; tells the log how to keep the new value.
  void step(int direction, Logger& log);

 private:
  double ms_;
};

}  // namespace avspeech::display
