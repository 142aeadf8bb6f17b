#include "client/display/frame_pacer.hpp"

#include <algorithm>
#include <thread>

namespace avspeech::display {

FramePacer::FramePacer(int fps, bool headless, bool simulate_stalls, unsigned seed, Clock::time_point start)
    : scheduled_(fps > 0 || (fps < 0 && headless)),
      headless_(headless),
      stalls_(simulate_stalls),
      period_(fps > 0 ? std::chrono::nanoseconds(1'000'000'000 / fps) : kAssumedRefreshPeriod),
      next_(start),
      random_(seed ? seed : std::random_device{}()),
      stall_ms_(static_cast<int>(kShortestStall.count()), static_cast<int>(kLongestStall.count())) {}

void FramePacer::wait() {
  if (stalls_) std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms_(random_)));
  if (scheduled_) {
    next_ += period_;
    if (next_ < Clock::now()) next_ = Clock::now();  // late: carry on, never catch up
    std::this_thread::sleep_until(next_);
  } else if (headless_) {
    std::this_thread::yield();
  }
}

void FpsMeter::frame_at(FramePacer::Clock::time_point now) {
  const double seconds = std::chrono::duration<double>(now - last_).count();
  fps_ = 0.9 * fps_ + 0.1 * (1.0 / std::max(1e-6, seconds));
  last_ = now;
}

}  // namespace avspeech::display
