// The display's frame pacing: a schedule at --fps N, and a screen refresh that is trusted
// only while presenting really waits for it.
// ctest-labels: unit;display
// ctest-link: avspeech_display_core
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "client/display/frame_pacer.hpp"

using avspeech::display::FramePacer;
using namespace std::chrono_literals;

namespace {

// Frames whose drawing and presenting take `present` each; the mean time per frame over
// `frames` after the first kVsyncProbeFrames.
std::chrono::duration<double, std::milli> frame_period(FramePacer& pacer, std::chrono::milliseconds present, int frames) {
  for (int i = 0; i < FramePacer::kVsyncProbeFrames; ++i) {
    std::this_thread::sleep_for(present);
    pacer.wait();
  }
  const auto start = FramePacer::Clock::now();
  for (int i = 0; i < frames; ++i) {
    std::this_thread::sleep_for(present);
    pacer.wait();
  }
  return (FramePacer::Clock::now() - start) / frames;
}

}  // namespace

TEST_CASE("a refresh said to pace the frames but returning at once is found out and replaced by a 60 Hz schedule") {
  FramePacer pacer(-1, /*vsync_paces=*/true, false, 1, FramePacer::Clock::now());
  const auto period = frame_period(pacer, 0ms, 30);
  INFO("mean frame period " << period.count() << " ms");
  CHECK(pacer.found_no_vsync());
  // Scheduled at 60 a second now (a busy machine makes frames later, never earlier).
  CHECK(period.count() > 15.0);
}

TEST_CASE("presents that wait for the refresh are left to pace the frames") {
  // As vsync does: each present takes most of a 60 Hz period.
  FramePacer pacer(-1, /*vsync_paces=*/true, false, 1, FramePacer::Clock::now());
  const auto period = frame_period(pacer, 16ms, 10);
  CHECK_FALSE(pacer.found_no_vsync());
  CHECK(period.count() < 30.0);  // at the refresh: no schedule of its own on top
}

TEST_CASE("without vsync the screen's refresh is a 60 Hz schedule; --fps 0 does not wait") {
  FramePacer screen(-1, /*vsync_paces=*/false, false, 1, FramePacer::Clock::now());
  CHECK(frame_period(screen, 0ms, 20).count() > 15.0);
  CHECK_FALSE(screen.found_no_vsync());  // nothing was trusted, nothing found out
  FramePacer uncapped(0, false, false, 1, FramePacer::Clock::now());
  CHECK(frame_period(uncapped, 0ms, 200).count() < 10.0);
}
