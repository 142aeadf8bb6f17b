#pragma once
// What the keyboard does in a window: q or Esc quits, f toggles full screen, s, c and l the
// status line, captions and lip-reading overlay, and in calibration mode Up and Down move the
// display latency.
#include "client/display/display_latency.hpp"
#include "client/display/screen.hpp"
#include "common/log.hpp"

namespace avspeech::display {

struct ShownOverlays {
  bool status = false, captions = false, lipreading = false;
};

class KeyControls {
 public:
  KeyControls(ShownOverlays shown, bool calibrate) : shown_(shown), calibrate_(calibrate) {}

  // Handles the window's pending events; false once the display is to quit.
  bool poll(Screen& screen, DisplayLatency& latency, Logger& log);
  const ShownOverlays& shown() const { return shown_; }

 private:
  ShownOverlays shown_;
  bool calibrate_;
};

}  // namespace avspeech::display
