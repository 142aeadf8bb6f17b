#include "client/display/head_projection.hpp"

#include <algorithm>
#include <cmath>

#include "client/display/geometry_math.hpp"

namespace avspeech::display {
namespace {

using animation::PoseParam;

// The nose stands out of the head over about this far from its tip (a Gaussian's reach),
// as wide as the nose's own wings.
constexpr double kNoseReachShare = 0.8;
// Beyond this many reaches squared the nose adds under e^-40 (4e-18) of its depth: below a
// double's resolution of the head's own depth, so exp() is not called there.
constexpr double kNoseNegligibleBeyond = 40;

}  // namespace

HeadProjection::HeadProjection(const animation::Pose& pose, const FaceLook& look) {
  const double yaw = pose[PoseParam::head_yaw] * animation::kHeadYawRangeDeg * kRadiansPerDegree;
  const double pitch = pose[PoseParam::head_pitch] * animation::kHeadPitchRangeDeg * kRadiansPerDegree;
  const double roll = pose[PoseParam::head_roll] * animation::kHeadRollRangeDeg * kRadiansPerDegree;
  rise_ = pose[PoseParam::head_rise] * animation::kHeadRiseRange;
  identity_ = yaw == 0 && pitch == 0 && roll == 0 && rise_ == 0;
  per_half_width_ = 1 / look.head_half_width;
  per_half_height_ = 1 / kHeadHalfHeight;
  depth_ = look.head_depth;
  nose_x_ = 0;
  nose_y_ = look.nose_y;
  nose_depth_ = look.nose_depth;
  per_nose_reach_ = 1 / std::max(1e-3, kNoseReachShare * look.nose_width);
  pivot_y_ = look.neck_pivot_y;
  cos_yaw_ = std::cos(yaw), sin_yaw_ = std::sin(yaw);
  cos_pitch_ = std::cos(pitch), sin_pitch_ = std::sin(pitch);
  cos_roll_ = std::cos(roll), sin_roll_ = std::sin(roll);
}

double HeadProjection::depth(FPoint p) const {
  const double u = p.x * per_half_width_, v = p.y * per_half_height_;
  const double on_head = 1 - u * u - v * v;
  const double surface = on_head > 0 ? depth_ * std::sqrt(on_head) : 0.0;
  const double dx = (p.x - nose_x_) * per_nose_reach_, dy = (p.y - nose_y_) * per_nose_reach_;
  const double from_nose = dx * dx + dy * dy;
  return from_nose < kNoseNegligibleBeyond ? surface + nose_depth_ * std::exp(-from_nose) : surface;
}

FPoint HeadProjection::scale_at(FPoint p) const {
  if (identity_) return {1, 1};
  constexpr double h = 1e-3;
  const FPoint o = (*this)(p), ex = (*this)({p.x + h, p.y}), ey = (*this)({p.x, p.y + h});
  return {std::hypot(ex.x - o.x, ex.y - o.y) / h, std::hypot(ey.x - o.x, ey.y - o.y) / h};
}

}  // namespace avspeech::display
