#pragma once
// What the text overlays say for a frame: the caption (the current sentence around its
// current word), the lip-reading line (the phoneme and viseme being heard) and the status
// line. The native display draws it with SDL2_ttf, the browser display on its canvas.
#include <string>

#include "client/core/frame_composer.hpp"

namespace avspeech::display {

struct OverlayText {
  std::string before, word, after;  // the caption: the current sentence around its current word
  std::string phoneme, viseme;      // lip-reading
  std::string status;
  std::string banner;               // shown whenever it is not empty, at the top
};

// It reads the frame's timeline, which its view keeps.
OverlayText overlay_text(const Frame& frame, const SpeechView& view, double fps);

}  // namespace avspeech::display
