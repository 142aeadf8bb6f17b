#pragma once
// avspeech-display's frame loop. Each frame asks what will be heard at the instant it is seen
// and draws that; nothing is queued or accumulated, so a late frame is simply a correct frame
// drawn late. One frame:
//   1. the window's keys (KeyControls);
//   2. the instant it will be seen: now plus the display's latency (DisplayLatency);
//   3. a view of the speech state for that instant: the one short lock, held for nothing else;
//   4. from the view, outside the lock: the frame (FrameComposer), the calibration flash and
//      the overlays' text;
//   5. the frame log line and the snapshots at audio positions;
//   6. drawing (Screen), the window's title, the periodic snapshot;
//   7. waiting for the next frame (FramePacer).
#include <chrono>
#include <memory>

#include "client/display/calibration_flash.hpp"
#include "client/display/display_latency.hpp"
#include "client/display/display_options.hpp"
#include "client/core/frame_composer.hpp"
#include "client/display/frame_log.hpp"
#include "client/display/frame_pacer.hpp"
#include "client/display/key_controls.hpp"
#include "client/display/screen.hpp"
#include "client/display/snapshots.hpp"
#include "client/display/speech_state.hpp"
#include "client/display/text_overlay.hpp"
#include "common/log.hpp"

namespace avspeech::display {

class FrameLoop {
 public:
  // The options say what else the loop does (frame log, snapshots, overlays, calibration,
  // pacing). `composer`, `state` and `screen` must outlive it.
  FrameLoop(const DisplayOptions& options, const FaceLook& look, const FrameComposer& composer,
            const SpeechState& state, Screen& screen, Logger& log);

  // Frames until the window is closed, q is pressed or --duration has passed.
  void run();

 private:
  using Clock = FramePacer::Clock;
  // What one frame shows.
  struct Shown {
    Frame frame;
    bool flash = false;
    OverlayText text;
  };

  bool frame();
  Shown compose(const SpeechView& view, double seconds) const;
  void draw(const Shown& shown);
  bool any_text() const;

  const DisplayOptions& o_;
  const FrameComposer& composer_;
  const SpeechState& state_;
  Screen& screen_;
  Logger& log_;
  const Clock::time_point start_;
  FramePacer pacer_;
  bool said_no_vsync_ = false;
  FpsMeter fps_;
  DisplayLatency latency_;
  KeyControls keys_;
  const CalibrationFlash flash_rule_;
  std::unique_ptr<FrameLog> frame_log_;
  PositionSnapshots position_snapshots_;
  PeriodicSnapshots periodic_snapshots_;
  std::unique_ptr<TextOverlay> overlay_;  // none without a font
};

}  // namespace avspeech::display
