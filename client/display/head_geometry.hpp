#pragma once
// The head, hair, ears, neck and shirt as outlines: pure functions of the face's look (and,
// for the head's outline and the chin's shadow, of the jaw), in face units.
#include <array>

#include "client/display/face_look.hpp"
#include "client/display/outline.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

// Behind everything else, moved by no pose.
struct BodyOutlines {
  Contour neck;             // convex
  Ellipse shirt;
  Ellipse neck_base;        // where the neck meets the shirt
};
BodyOutlines body_outlines(const FaceLook& look);

// The hair behind the head and its sheen, and the ears; moved by no pose.
struct EarOutline {
  Ellipse outer, inner;
};
struct HairOutlines {
  Strip behind;              // a: the viewer's left side, b: the right, crown downwards
  Stroke sheen;
  std::array<EarOutline, 2> ears;  // left, right
};
HairOutlines hair_outlines(const FaceLook& look);

// The soft shadow under the chin (drawn fading out towards its outline), following the jaw.
Ellipse chin_shadow(const animation::Pose& pose, const FaceLook& look);
// Whether the chin's shadow, whatever the jaw does, stays more than `margin` below the hair
// and the ears, so that it can be painted after them without changing them.
bool chin_shadow_clear_of_hair(const FaceLook& look, double margin);

struct HeadOutlines {
  Strip outline;             // a: the viewer's left side, b: the right, crown to chin
  Strip fringe;              // the hair over the forehead: a the head's top, b the hairline
  std::array<Ellipse, 2> cheeks;  // drawn fading out towards their outlines
};
HeadOutlines head_outlines(const animation::Pose& pose, const FaceLook& look);

}  // namespace avspeech::display
