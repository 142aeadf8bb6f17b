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

FPoint HeadProjection::operator()(FPoint p) const {
  if (identity_) return p;
  const double z = depth(p);
  // yaw: the front turns towards +x (the face's own left, the viewer's right)
  const double x1 = p.x * cos_yaw_ + z * sin_yaw_;
  const double z1 = z * cos_yaw_ - p.x * sin_yaw_;
  // pitch about the pivot: raising the face moves its front up (-y)
  const double y0 = p.y - pivot_y_;
  const double y1 = y0 * cos_pitch_ - z1 * sin_pitch_;
  // roll about the pivot: the top goes towards +x
  const double x2 = x1 * cos_roll_ - y1 * sin_roll_;
  const double y2 = x1 * sin_roll_ + y1 * cos_roll_;
  return {x2, y2 + pivot_y_ - rise_};
}

FPoint HeadProjection::scale_at(FPoint p) const {
  if (identity_) return {1, 1};
  constexpr double h = 1e-3;
  const FPoint o = (*this)(p), ex = (*this)({p.x + h, p.y}), ey = (*this)({p.x, p.y + h});
  return {std::hypot(ex.x - o.x, ex.y - o.y) / h, std::hypot(ey.x - o.x, ey.y - o.y) / h};
}

}  // namespace avspeech::display
