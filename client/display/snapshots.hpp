#pragma once
// PNGs of what avspeech-display shows: the frame for exact audio positions of the current
// utterance (--snapshot AUDIO_MS=FILE.png) and, headless, the screen every few seconds
// (--snapshot-every DIR).
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "client/display/display_options.hpp"
#include "client/display/face_renderer.hpp"
#include "client/core/frame_composer.hpp"
#include "client/display/screen.hpp"

namespace avspeech::display {

// The frame for an exact audio position, drawn from the same pure function as every frame
// (into an offscreen face of its own), once the current utterance has reached it.
class PositionSnapshots {
 public:
  PositionSnapshots(std::vector<Snapshot> wanted, int width, int height, FaceLook look);

  // Saves each wanted snapshot that `frame`, composed from `view`, has reached.
  void take(const FrameComposer& composer, const Frame& frame, const SpeechView& view, double local_seconds);

 private:
  std::vector<Snapshot> wanted_;
  int width_, height_;
  FaceLook look_;
  std::unique_ptr<OffscreenFace> offscreen_;  // made for the first one
};

// The screen as it is, every kPeriod, into DIR/frame-SECONDS.png.
class PeriodicSnapshots {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::seconds kPeriod{2};

  // Creates `dir`; an empty one takes none.
  PeriodicSnapshots(std::string dir, Clock::time_point start);
  // `seconds`: since the display started.
  void take(Screen& screen, Clock::time_point now, double seconds);

 private:
  std::string dir_;
  Clock::time_point next_;
};

}  // namespace avspeech::display
