#include "common/animation/pose.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace avspeech::animation {
namespace {
constexpr std::array<std::string_view, kPoseParamCount> kNames = {
    "jaw",    "spread", "protrusion", "upper_lip_raise", "lower_lip_tuck", "lip_closure",
    "mouth_corners", "tongue", "teeth", "blink", "brow_raise", "brow_furrow",
    "head_yaw", "head_pitch", "head_roll", "head_rise", "gaze_yaw", "gaze_pitch"};
}

ParamGroup param_group(PoseParam p) {
  switch (p) {
    case PoseParam::jaw:
    case PoseParam::tongue:
    case PoseParam::teeth: return ParamGroup::jaw;
    case PoseParam::blink:
    case PoseParam::brow_raise:
    case PoseParam::brow_furrow:
    case PoseParam::head_yaw:
    case PoseParam::head_pitch:
    case PoseParam::head_roll:
    case PoseParam::head_rise:
    case PoseParam::gaze_yaw:
    case PoseParam::gaze_pitch: return ParamGroup::face;
    default: return ParamGroup::lips;
  }
}

std::string_view param_name(PoseParam p) { return kNames.at(static_cast<std::size_t>(p)); }

std::optional<PoseParam> param_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i)
    if (kNames[i] == name) return static_cast<PoseParam>(i);
  return std::nullopt;
}

double param_min(PoseParam p) {
  switch (p) {
    case PoseParam::spread:
    case PoseParam::mouth_corners:
    case PoseParam::brow_raise:
    case PoseParam::head_yaw:
    case PoseParam::head_pitch:
    case PoseParam::head_roll:
    case PoseParam::head_rise:
    case PoseParam::gaze_yaw:
    case PoseParam::gaze_pitch: return -1.0;
    default: return 0.0;
  }
}

std::string_view param_unit_suffix(PoseParam p) {
  if (p == PoseParam::head_rise) return "_face_units";
  return param_unit_range(p) == 1.0 ? "" : "_deg";
}

double param_unit_range(PoseParam p) {
  switch (p) {
    case PoseParam::head_yaw: return kHeadYawRangeDeg;
    case PoseParam::head_pitch: return kHeadPitchRangeDeg;
    case PoseParam::head_roll: return kHeadRollRangeDeg;
    case PoseParam::head_rise: return kHeadRiseRange;
    case PoseParam::gaze_yaw: return kGazeYawRangeDeg;
    case PoseParam::gaze_pitch: return kGazePitchRangeDeg;
    default: return 1.0;
  }
}

Pose Pose::clamped() const {
  Pose out = *this;
  for (PoseParam p : all_params()) out[p] = std::clamp(out[p], param_min(p), param_max(p));
  return out;
}

double Pose::distance(const Pose& o) const {
  double d = 0;
  for (std::size_t i = 0; i < kPoseParamCount; ++i) d = std::max(d, std::abs(values[i] - o.values[i]));
  return d;
}

Pose lerp(const Pose& a, const Pose& b, double t) {
  Pose out;
  for (std::size_t i = 0; i < kPoseParamCount; ++i) out.values[i] = a.values[i] + (b.values[i] - a.values[i]) * t;
  return out;
}

double cosine_ease(double t) { return (1.0 - std::cos(std::numbers::pi * std::clamp(t, 0.0, 1.0))) / 2.0; }

Pose cosine_blend(const Pose& s0, const Pose& s, double t) { return lerp(s0, s, cosine_ease(t)); }

}  // namespace avspeech::animation
