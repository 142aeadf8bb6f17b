#include "client/display/brow_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "client/display/geometry_math.hpp"

namespace avspeech::display {
namespace {

// The brow lies a little outwards of the eye: this share of its width inside the eye's
// centre, the rest outside.
constexpr double kInnerShare = 0.45, kOuterShare = 0.55;
// The arch is part of a sine, its peak past the middle towards the outer end, and the
// outer end sits slightly lower than the inner one.
constexpr double kArchFrom = 0.18, kArchSpan = 0.72, kOuterDrop = 0.006;
// A raised brow rises less at its outer end (by this share); a furrow pulls the inner end
// down and in, fading out along the brow as (1 - u)^2.
constexpr double kOuterRaiseShare = 0.25;
// Thick at the inner end, half as thick at the outer one; the ends round off over the first
// and last few samples.
constexpr double kInnerRound = 7, kInnerStart = 0.35, kOuterRound = 5, kOuterStart = 0.2;

}  // namespace

Stroke brow_outline(const animation::Pose& pose, const FaceLook& L, Side side_) {
  const double side = sign(side_);
  const double raise = std::clamp(pose[animation::PoseParam::brow_raise], -1.0, 1.0);
  const double furrow = clamp01(pose[animation::PoseParam::brow_furrow]);
  const double inner_x = side * (L.eye_dx - L.brow_width * kInnerShare);
  const double outer_x = side * (L.eye_dx + L.brow_width * kOuterShare);
  const double base = L.eye_y + L.brow_y;
  const double arch = L.brow_arch + L.brow_arch_raise * std::max(raise, 0.0);
  Stroke s = with_room<Stroke>(kBrowSamples);
  for (int i = 0; i < kBrowSamples; ++i) {
    const double u = static_cast<double>(i) / (kBrowSamples - 1);  // 0 inner .. 1 outer
    double x = lerp(inner_x, outer_x, u);
    double y = base - arch * std::sin(kPi * (kArchFrom + kArchSpan * u)) + kOuterDrop * u;
    y -= raise * L.brow_raise_range * (1.0 - kOuterRaiseShare * u);
    const double inner_w = (1 - u) * (1 - u);
    y += furrow * L.brow_furrow_range * inner_w;
    x -= side * furrow * L.brow_furrow_pull * inner_w;
    s.points.push_back({x, y});
    const double ends = std::min(1.0, u * kInnerRound + kInnerStart) * std::min(1.0, (1 - u) * kOuterRound + kOuterStart);
    s.half_widths.push_back(L.brow_thickness / 2 * (0.5 + 0.5 * (1 - u)) * ends);
  }
  return s;
}

}  // namespace avspeech::display
