#pragma once
// The nose as strokes, from the face's look alone (no pose moves it), in face units.
#include <array>

#include "client/display/face_look.hpp"
#include "client/display/outline.hpp"

namespace avspeech::display {

struct NoseOutlines {
  Stroke bridge_shadow;         // a soft shadow down one side of the bridge
  std::array<Stroke, 2> wings;  // the nostrils' wings, left and right
  Stroke tip;                   // the tip's underside
};

NoseOutlines nose_outlines(const FaceLook& look);

}  // namespace avspeech::display
