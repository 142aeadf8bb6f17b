#pragma once
// What the text overlays say for a frame: the caption (the current sentence, its current
// word highlighted), the lip-reading line (the phoneme and viseme being heard) and the status
// line. The caption comes as the runs to draw one after another, spaces included, so that
// every display lays it out alike: the native display draws them with SDL2_ttf, the browser
// display (through the engine, client/engine/) on its canvas.
#include <string>
#include <vector>

#include "client/core/frame_composer.hpp"

namespace avspeech::display {

struct CaptionRun {
  std::string text;
  bool highlighted = false;  // the word being heard
  bool operator==(const CaptionRun&) const = default;
};

struct OverlayText {
  std::vector<CaptionRun> caption;  // empty: no caption
  std::string phoneme, viseme;      // lip-reading
  std::string status;
  std::string banner;               // shown whenever it is not empty, at the top
};

// It reads the frame's timeline, which its view keeps.
OverlayText overlay_text(const Frame& frame, const SpeechView& view, double fps);

}  // namespace avspeech::display
