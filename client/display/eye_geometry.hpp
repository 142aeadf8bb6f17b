#pragma once
// One eye as outlines: a pure function of the pose (blink) and the face's look, in face
// units, back to front in the order they are painted.
#include "client/display/face_look.hpp"
#include "client/display/outline.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

inline constexpr int kEyeSamples = 25;

struct EyeOutlines {
  Strip white;          // a: the eye's top contour, b: its bottom one (kEyeSamples points each,
                        // from the viewer's left corner to the right)
  Ellipse iris_rim, iris, pupil, highlight;
  Ring surround;        // skin around the eye's outline, hiding the iris beyond it
  Strip upper_lid;      // from above the top contour down to the lid's edge (b)
  Stroke crease;        // above the lid
  Stroke lower_lid;     // along the bottom contour
  Stroke lashes;        // along the lid's edge, with a flick at the outer corner
};

EyeOutlines eye_outlines(const animation::Pose& pose, const FaceLook& look, Side side);

}  // namespace avspeech::display
