#include "client/display/display_latency.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace avspeech::display {

std::int64_t DisplayLatency::ns() const { return std::llround(ms_ * 1e6); }

void DisplayLatency::step(int direction, Logger& log) {
  ms_ = std::max(0.0, std::round(ms_) + (direction > 0 ? kStepMs : -kStepMs));
  const std::string ms = std::to_string(std::lround(ms_));
  log.info("display latency " + ms + " ms; to keep it, put `display-latency-ms = " + ms +
           "` in the display's config file");
}

}  // namespace avspeech::display
