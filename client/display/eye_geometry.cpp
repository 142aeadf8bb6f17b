#include "client/display/eye_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "client/display/geometry_math.hpp"

namespace avspeech::display {
namespace {

// The eye's outline: the top contour rounder than the bottom one (exponents of 1 - u^2),
// the bottom this share of the top's height, the top's highest point this share of the
// half-width towards the nose.
constexpr double kTopRoundness = 0.72, kBottomRoundness = 0.9, kBottomHeight = 0.82, kTopPeakShift = 0.10;
// The iris sits slightly low (as in a relaxed gaze), inside a darker rim; the highlight is
// up and to the viewer's right on both eyes, as from one light.
constexpr double kIrisDrop = 0.002, kRimSize = 1.06;
constexpr double kHighlightX = 0.38, kHighlightY = 0.42, kHighlightSize = 0.42;
// The skin mask reaches this far beyond the outline (in half-widths and half-heights):
// past where the iris could show.
constexpr double kMaskWidth = 1.5, kMaskHeight = 2.3;
// The lid starts above the top contour so its edge is anti-aliased against skin, not white;
// a closed lid comes down slightly past the bottom contour.
constexpr double kLidAbove = 0.004, kLidOvershoot = 0.0015;
// The crease lies above the lid, closer to it at the corners, and fades out there. On both
// eyes it runs from the fifth sample to the fourth from the end, one sample further at the
// viewer's right than at the left, as the face has always been drawn.
constexpr double kLidCreaseAbove = 0.016, kLidCreaseCorners = 0.008, kLidCreaseWidth = 0.0022;
constexpr int kLidCreaseFrom = 4, kLidCreaseTo = kEyeSamples - 3;
constexpr double kLowerLidBelow = 0.001, kLowerLidWidth = 0.0018;
constexpr int kLowerLidFrom = 3, kLowerLidTo = kEyeSamples - 3;
// Lashes: heavier towards the outer corner, never thinner than kLashMinWidth, ending in a
// flick up and out.
constexpr double kLashBase = 0.45, kLashOuter = 0.75, kLashTaper = 0.25, kLashMinWidth = 0.0008;
constexpr double kFlickOut = 0.014, kFlickUp = 0.010, kFlickWidth = 0.0006;

// Half-widths along samples [from, to) of a line across the eye, thinning to 0 at the corners.
std::vector<double> tapered(double width, int from, int to) {
  std::vector<double> w;
  for (int i = from; i < to; ++i) {
    const double u = across(i, kEyeSamples);
    w.push_back(width * std::sqrt(std::max(0.0, 1 - u * u)));
  }
  return w;
}

}  // namespace

EyeOutlines eye_outlines(const animation::Pose& pose, const FaceLook& L, Side side_) {
  const double side = sign(side_);
  const double ex = side * L.eye_dx, ey = L.eye_y;
  const double hw = L.eye_width / 2, hh = L.eye_height / 2;
  EyeOutlines e;
  e.white = with_room<Strip>(kEyeSamples);
  e.upper_lid = with_room<Strip>(kEyeSamples);
  e.crease = with_room<Stroke>(kEyeSamples);
  e.lower_lid = with_room<Stroke>(kEyeSamples);
  e.lashes = with_room<Stroke>(kEyeSamples + 1);
  e.surround.inner.reserve(2 * kEyeSamples);
  e.surround.outer.reserve(2 * kEyeSamples);
  Contour& top = e.white.a;
  Contour& bottom = e.white.b;
  for (int i = 0; i < kEyeSamples; ++i) {
    const double u = across(i, kEyeSamples);
    const double x = ex + u * hw;
    const double tilt = -L.eye_tilt * u * side;  // outer corners up
    const double q = std::max(0.0, 1 - u * u);
    const double lift = 1 + kTopPeakShift * (-u * side);
    top.push_back({x, ey - hh * std::pow(q, kTopRoundness) * lift + tilt});
    bottom.push_back({x, ey + hh * kBottomHeight * std::pow(q, kBottomRoundness) + tilt});
  }

  // The gaze turns the eyeball: the iris moves over its front (the skin around the eye
  // covers what would leave the eye's outline).
  const double look_x = std::sin(pose[animation::PoseParam::gaze_yaw] * animation::kGazeYawRangeDeg * kRadiansPerDegree);
  const double look_y = std::sin(pose[animation::PoseParam::gaze_pitch] * animation::kGazePitchRangeDeg * kRadiansPerDegree);
  const FPoint iris{ex + L.eyeball_radius * look_x, ey + kIrisDrop - L.eyeball_radius * look_y};
  e.iris_rim = {iris, L.iris_radius * kRimSize, L.iris_radius * kRimSize};
  e.iris = {iris, L.iris_radius, L.iris_radius};
  e.pupil = {iris, L.pupil_radius, L.pupil_radius};
  e.highlight = {{iris.x + L.iris_radius * kHighlightX, iris.y - L.iris_radius * kHighlightY},
                 L.pupil_radius * kHighlightSize, L.pupil_radius * kHighlightSize};

  // the outline all round, and the same directions from the centre further out
  for (int i = 0; i < kEyeSamples; ++i) e.surround.inner.push_back(top[i]);
  for (int i = kEyeSamples - 2; i > 0; --i) e.surround.inner.push_back(bottom[i]);
  for (const auto& p : e.surround.inner) {
    const double ang = std::atan2((p.y - ey) / hh, (p.x - ex) / hw);
    e.surround.outer.push_back({ex + std::cos(ang) * hw * kMaskWidth, ey + std::sin(ang) * hh * kMaskHeight});
  }

  const double cover = lerp(L.lid_rest, 1.0, clamp01(pose[animation::PoseParam::blink]));
  for (int i = 0; i < kEyeSamples; ++i) {
    e.upper_lid.a.push_back({top[i].x, top[i].y - kLidAbove});
    e.upper_lid.b.push_back({top[i].x, lerp(top[i].y, bottom[i].y + kLidOvershoot * cover, cover)});
  }

  for (int i = kLidCreaseFrom; i < kLidCreaseTo; ++i) {
    const double u = across(i, kEyeSamples);
    e.crease.points.push_back({top[i].x, top[i].y - kLidCreaseAbove + kLidCreaseCorners * u * u});
  }
  e.crease.half_widths = tapered(kLidCreaseWidth, kLidCreaseFrom, kLidCreaseTo);

  for (int i = kLowerLidFrom; i < kLowerLidTo; ++i) e.lower_lid.points.push_back({bottom[i].x, bottom[i].y + kLowerLidBelow});
  e.lower_lid.half_widths = tapered(kLowerLidWidth, kLowerLidFrom, kLowerLidTo);

  const Contour& edge = e.upper_lid.b;
  Stroke& lashes = e.lashes;
  for (int i = 0; i < kEyeSamples; ++i) {
    const double u = across(i, kEyeSamples);
    const double outer = std::max(0.0, u * side);
    lashes.points.push_back(edge[i]);
    lashes.half_widths.push_back(L.lash_width / 2 * (kLashBase + kLashOuter * outer) *
                                     std::pow(std::max(0.0, 1 - u * u), kLashTaper) +
                                 kLashMinWidth);
  }
  const FPoint corner = side > 0 ? edge[kEyeSamples - 1] : edge[0];
  const FPoint flick{corner.x + side * kFlickOut, corner.y - kFlickUp};
  if (side > 0) {
    lashes.points.push_back(flick);
    lashes.half_widths.push_back(kFlickWidth);
  } else {
    lashes.points.insert(lashes.points.begin(), flick);
    lashes.half_widths.insert(lashes.half_widths.begin(), kFlickWidth);
  }
  return e;
}

}  // namespace avspeech::display
