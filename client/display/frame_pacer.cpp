#include "client/display/frame_pacer.hpp"

#include <algorithm>
#include <thread>

namespace avspeech::display {

FramePacer::FramePacer(int fps, bool vsync_paces, bool simulate_stalls, unsigned seed, Clock::time_point start)
    : scheduled_(fps > 0 || (fps < 0 && !vsync_paces)),
      follows_vsync_(fps < 0 && vsync_paces),
      stalls_(simulate_stalls),
      last_frame_(start),
      period_(fps > 0 ? std::chrono::nanoseconds(1'000'000'000 / fps) : kAssumedRefreshPeriod),
      next_(start),
      random_(seed ? seed : std::random_device{}()),
      stall_ms_(static_cast<int>(kShortestStall.count()), static_cast<int>(kLongestStall.count())) {}

void FramePacer::wait() {
  if (follows_vsync_) probe_vsync(Clock::now());
  if (stalls_) std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms_(random_)));
  if (scheduled_) {
    next_ += period_;
    if (next_ < Clock::now()) next_ = Clock::now();  // late: carry on, never catch up
    std::this_thread::sleep_until(next_);
  } else {
    std::this_thread::yield();
  }
  last_frame_ = Clock::now();
}

void FramePacer::probe_vsync(Clock::time_point now) {
  // How long drawing and presenting the frame took (from the end of the last wait: the
  // pacer's own sleeps and stalls are not in it). Presenting waits for the refresh if vsync
  // works, so most frames then take a good part of a refresh period.
  probed_.push_back(now - last_frame_);
  if (static_cast<int>(probed_.size()) >= kVsyncProbeFrames) {
    std::nth_element(probed_.begin(), probed_.begin() + kVsyncProbeFrames / 2, probed_.end());
    if (probed_[kVsyncProbeFrames / 2] < kNoVsyncBelow) {
      found_no_vsync_ = true;
      scheduled_ = true;
      next_ = now;
    }
    follows_vsync_ = false;  // decided, either way
    probed_.clear();
  }
}

void FpsMeter::frame_at(FramePacer::Clock::time_point now) {
  const double seconds = std::chrono::duration<double>(now - last_).count();
  fps_ = 0.9 * fps_ + 0.1 * (1.0 / std::max(1e-6, seconds));
  last_ = now;
}

}  // namespace avspeech::display
