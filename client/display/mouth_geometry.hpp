#pragma once
// The mouth as outlines: a pure function of the pose and the face's look, in face units,
// back to front in the order they are painted. The parts that the pose hides (no teeth, no
// tongue, lips that touch) are absent.
//
// The lips' contours are sampled at kMouthSamples points from the viewer's left corner
// (index 0) to the right one; the upper lip's lower edge is the opening's upper edge and
// the lower lip's upper edge its lower edge, point for point.
#include <optional>
#include <vector>

#include "client/display/face_look.hpp"
#include "client/display/outline.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

inline constexpr int kMouthSamples = 41;

struct MouthOutlines {
  // Between the lips' inner edges (a: the upper lip's, b: the lower lip's); absent when they
  // touch.
  std::optional<Strip> opening;
  std::optional<Strip> tongue;       // lying on the floor of the mouth
  std::optional<Strip> lower_teeth;
  Strip lower_lip;                   // a: its upper (inner) edge, b: its lower (outer) edge
  Ellipse lower_lip_highlight;       // a soft sheen, drawn fading out towards its outline
  std::optional<Strip> upper_teeth;  // hanging from the upper lip, onto a tucked lower lip
  std::optional<Strip> tongue_tip;   // a high tongue (th, l) between the teeth
  Strip upper_lip;                   // a: its upper (outer) edge, b: its lower (inner) edge
  std::optional<Stroke> lip_line;    // where (nearly) closed lips meet
  std::vector<Stroke> creases;       // smile or frown lines beyond the corners: none or two
};

MouthOutlines mouth_outlines(const animation::Pose& pose, const FaceLook& look);

}  // namespace avspeech::display
