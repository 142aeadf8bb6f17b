#pragma once
// When the next frame starts, and how fast frames come.
//
// At --fps N a frame starts every 1/N s; a late one is followed at once and the schedule
// carries on from there (frames are never hurried to catch up). By default a window's frames
// wait for the vertical refresh (vsync) and headless ones come at 60 per second, a screen's
// refresh; at --fps 0 they follow each other at once. A renderer that says it waits for the
// refresh but does not (Xvfb, some drivers: frames come back in well under a millisecond) is
// found out within a few frames, and the frames are scheduled at 60 per second instead.
// --simulate-stalls pauses before each frame as long as the patent's face generator takes to
// make one (US 5,657,426: "the times for the face generator to generate a face configuration
// range from 28 to 117 milliseconds"), so that frames come at the irregular, unpredictable
// intervals the design must stay in sync through.
#include <chrono>
#include <random>
#include <vector>

namespace avspeech::display {

class FramePacer {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::milliseconds kShortestStall{28}, kLongestStall{117};
  // The refresh assumed when frames follow vsync, for the default display latency.
  static constexpr std::chrono::nanoseconds kAssumedRefreshPeriod{16'666'667};  // 60 Hz

  // Drawing and presenting this short, in the median of the first kVsyncProbeFrames frames,
  // means presenting did not wait for the refresh.
  static constexpr std::chrono::microseconds kNoVsyncBelow{4000};
  static constexpr int kVsyncProbeFrames = 15;

  // `fps` N > 0: N a second; 0: at once; negative: the screen's refresh, which presenting a
  // frame waits for when `vsync_paces` (a window whose renderer has vsync), else
  // kAssumedRefreshPeriod. `seed` 0: a random one.
  FramePacer(int fps, bool vsync_paces, bool simulate_stalls, unsigned seed, Clock::time_point start);

  // 1/fps, or kAssumedRefreshPeriod.
  std::chrono::nanoseconds period() const { return period_; }
  // Between one frame and the next.
  void wait();
  // Vsync was said to pace the frames and turned out not to: they are scheduled now (once).
  bool found_no_vsync() const { return found_no_vsync_; }

 private:
  void probe_vsync(Clock::time_point now);

  bool scheduled_, follows_vsync_, stalls_;
  bool found_no_vsync_ = false;
  std::vector<std::chrono::nanoseconds> probed_;  // frame periods while following vsync
  Clock::time_point last_frame_;
  std::chrono::nanoseconds period_;
  Clock::time_point next_;
  std::mt19937 random_;
  std::uniform_int_distribution<int> stall_ms_;
};

// Frames per second, smoothed over the last ten or so.
class FpsMeter {
 public:
  explicit FpsMeter(FramePacer::Clock::time_point start) : last_(start) {}
  void frame_at(FramePacer::Clock::time_point now);
  double fps() const { return fps_; }

 private:
  FramePacer::Clock::time_point last_;
  double fps_ = 0;
};

}  // namespace avspeech::display
