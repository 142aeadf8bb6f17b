#pragma once
// One brow as a stroke: a pure function of the pose (brow_raise, brow_furrow) and the
// face's look, in face units.
#include "client/display/face_look.hpp"
#include "client/display/outline.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

inline constexpr int kBrowSamples = 20;

// From the inner end (points[0], towards the nose) to the outer one.
Stroke brow_outline(const animation::Pose& pose, const FaceLook& look, Side side);

}  // namespace avspeech::display
