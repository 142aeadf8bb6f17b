#include "client/display/mouth_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "client/display/geometry_math.hpp"

namespace avspeech::display {
namespace {

using animation::Pose;
using animation::PoseParam;

// Teeth and tongue reach this far (face units) under the lip they stand on or hang from, so
// that no line of the cavity shows between them.
constexpr double kUnderLip = 0.002;
// Parts thinner than this (face units) are left out: they would cover no pixel.
constexpr double kOpenGap = 1e-5;  // the opening, at the middle
constexpr double kPartGap = 1e-4;  // tongue and teeth, and the opening they show through

// How far the outer lip edges lie from the inner ones across the mouth: the lips are
// fullest in the middle and taper into the corners, the lower lip a little more fully.
constexpr double kUpperLipTaper = 0.55, kLowerLipTaper = 0.6;
// The cupid's bow: a dip of this share of the upper lip's height at the middle, this wide
// (in u), with a peak either side.
constexpr double kBowDip = 0.24, kBowDipWidth = 0.13;
constexpr double kBowPeak = 0.06, kBowPeakAt = 0.3, kBowPeakWidth = 0.15;

// The tongue at rest lies on the floor of the mouth, this share of the opening wide, and
// rises (tongue = 1) to fill more of the gap; its tip shows between the teeth from
// tongue = 0.3 on, fully at 0.75 (th, l: the face file's TH and nn poses).
constexpr double kTongueWidth = 0.72;
constexpr double kTongueLow = 0.12, kTongueRise = 0.55;
constexpr double kTipFrom = 0.3, kTipFull = 0.75;
constexpr double kTipWidth = 0.42, kTipHeight = 0.55, kTipRoundness = 0.6;
// The lower teeth show more as the jaw drops: this share of their height with the jaw closed.
constexpr double kLowerTeethClosed = 0.35;

// The lower lip's sheen: centred a little right of the middle and under its inner edge.
constexpr double kSheenX = 0.12, kSheenDepth = 0.45, kSheenWidth = 0.36, kSheenHeight = 0.28;

// The line where closed lips meet darkens in over the last kLineFade of the gap, reaches
// a little past the inner corners, and is this wide (half widths) in the middle and at the
// ends.
constexpr double kLineFade = 0.012, kLineReach = 1.02;
constexpr double kLineWidth = 0.0026, kLineMinWidth = 0.0006, kLineTaper = 0.3;

// Smile and frown creases: shown beyond |mouth_corners| = kCreaseFrom, fully from
// kCreaseFull; a short curve from just outside the corner, up for a smile, down for a frown.
constexpr double kCreaseFrom = 0.15, kCreaseFull = 0.6;
constexpr double kCreaseGap = 0.004, kCreaseReach = 0.016, kCreaseRise = 0.022;
constexpr double kCreaseOut = 0.008, kCreaseBend = 0.01, kCreaseWidth = 0.0022;
constexpr int kCreaseSamples = 8;

// The mouth's proportions for one pose: everything its outlines are drawn from.
struct MouthShape {
  double jaw, prot, tuck, closure, corners, tongue, teeth;
  double w_out, w_in;      // half-widths of the mouth and of the opening
  double y_upper, y_lower; // the inner lip edges at the middle
  double corner_y;
  double profile_p;        // the exponent of the inner edges' profile
  double t_up, t_low;      // lip thicknesses at the middle
  double teeth_hw;

  double gap() const { return y_lower - y_upper; }
  double profile(double u) const { return std::pow(std::max(0.0, 1 - u * u), profile_p); }
  // The upper and the lower lip's inner edge at x.
  struct Inner {
    double upper, lower;
  };
  Inner inner_at(double x) const {
    const double p = profile(x / w_in);
    return {corner_y + (y_upper - corner_y) * p, corner_y + (y_lower - corner_y) * p};
  }
  // The front teeth's visible height across the arch: flat in front, rounded at the sides.
  double teeth_window(double x) const {
    const double v = x / teeth_hw;
    return std::sqrt(std::max(0.0, 1 - v * v * v * v));
  }
};

MouthShape shape_of(const Pose& pose, const FaceLook& L) {
  MouthShape m{};
  m.jaw = clamp01(pose[PoseParam::jaw]);
  const double spread = std::clamp(pose[PoseParam::spread], -1.0, 1.0);
  m.prot = clamp01(pose[PoseParam::protrusion]);
  const double raise = clamp01(pose[PoseParam::upper_lip_raise]);
  m.tuck = clamp01(pose[PoseParam::lower_lip_tuck]);
  m.closure = clamp01(pose[PoseParam::lip_closure]);
  m.corners = std::clamp(pose[PoseParam::mouth_corners], -1.0, 1.0);
  m.tongue = clamp01(pose[PoseParam::tongue]);
  m.teeth = clamp01(pose[PoseParam::teeth]);

  const double rounding = clamp01(std::max(-spread, 0.0) * L.lip_rounding_by_spread + m.prot * L.lip_rounding_by_protrusion);
  const double spreading = std::max(spread, 0.0);
  m.w_out = L.mouth_width / 2 *
            (spread >= 0 ? 1 + L.mouth_spread_widening * spread : 1 + L.mouth_rounding_narrowing * spread) *
            (1 - L.mouth_protrusion_narrowing * m.prot) * (1 - L.mouth_jaw_narrowing * m.jaw);
  // the jaw opens the lips, protruded lips keep a small hole, closure seals them
  const double open = L.max_opening * (m.jaw + L.protruded_opening * m.prot * (1 - m.jaw)) * (1 - m.closure);
  const double lift = L.upper_lip_raise_range * raise * (1 - m.closure);
  const double my = L.mouth_y;
  m.y_upper = my - L.upper_lip_opening_share * open - lift;
  m.y_lower = my + (1 - L.upper_lip_opening_share) * open;
  // f/v: the lower lip comes up under the upper teeth
  m.y_lower = std::max(m.y_upper, lerp(m.y_lower, m.y_upper + L.tooth_height * L.tucked_lip_height, m.tuck));
  m.corner_y = my + L.corner_drop * open - m.corners * L.corner_range;
  m.corner_y = lerp(m.corner_y, (m.y_upper + m.y_lower) / 2 - m.corners * L.corner_range, m.tuck);
  m.w_in = m.w_out * (L.mouth_inner_width - L.mouth_rounded_inner_narrowing * rounding);
  m.profile_p = L.lip_profile_exponent + L.lip_profile_spread * spreading - L.lip_profile_rounding * rounding;
  m.t_up = L.upper_lip_thickness * (1 + L.upper_lip_protrusion_thickening * m.prot) *
           (1 - L.lip_spread_thinning * spreading) * (1 - L.lip_press_thinning * m.closure);
  m.t_low = L.lower_lip_thickness * (1 + L.lower_lip_protrusion_thickening * m.prot) *
            (1 - L.lip_spread_thinning * spreading) * (1 - L.lower_lip_tuck_thinning * m.tuck) *
            (1 - L.lip_press_thinning * m.closure);
  m.teeth_hw = L.teeth_width / 2;
  return m;
}

// The lips' inner edges: a the upper lip's, b the lower lip's.
Strip inner_edges(const MouthShape& m) {
  Strip s = with_room<Strip>(kMouthSamples);
  for (int i = 0; i < kMouthSamples; ++i) {
    const double x = across(i, kMouthSamples) * m.w_in;
    const auto inner = m.inner_at(x);
    s.a.push_back({x, inner.upper});
    s.b.push_back({x, inner.lower});
  }
  return s;
}

// A part standing on the lower lip's inner edge, `half_width` either side of the middle and
// height(x) tall, but never above the upper lip's inner edge.
template <typename Height>
Strip standing_on_lower_lip(const MouthShape& m, double half_width, Height height) {
  Strip s = with_room<Strip>(kMouthSamples);
  for (int i = 0; i < kMouthSamples; ++i) {
    const double x = across(i, kMouthSamples) * half_width;
    const auto inner = m.inner_at(x);
    const double bottom = inner.lower + kUnderLip;
    s.a.push_back({x, std::max(inner.upper, bottom - kUnderLip - height(x))});
    s.b.push_back({x, bottom});
  }
  return s;
}

std::optional<Strip> tongue_of(const MouthShape& m) {
  if (m.tongue <= 0.01 || m.gap() <= kPartGap) return std::nullopt;
  const double half = m.w_in * kTongueWidth;
  const double height = m.gap() * (kTongueLow + kTongueRise * m.tongue);
  return standing_on_lower_lip(m, half, [&](double x) {
    const double v = x / half;
    return height * std::sqrt(std::max(0.0, 1 - v * v));
  });
}

// Shown by `teeth` as the jaw opens, hidden by a tucked lower lip.
std::optional<Strip> lower_teeth_of(const MouthShape& m, const FaceLook& L) {
  const double low_h = L.lower_tooth_height * m.teeth * (kLowerTeethClosed + (1 - kLowerTeethClosed) * m.jaw) * (1 - m.tuck);
  if (low_h <= 1e-4 || m.gap() <= kPartGap) return std::nullopt;
  return standing_on_lower_lip(m, std::min(m.w_in, m.teeth_hw), [&](double x) { return low_h * m.teeth_window(x); });
}

Strip lower_lip_of(const MouthShape& m, const Strip& inner) {
  Strip s = with_room<Strip>(kMouthSamples);
  s.a = inner.b;
  for (int i = 0; i < kMouthSamples; ++i) {
    const double u = across(i, kMouthSamples);
    const double x = u * m.w_out;
    s.b.push_back({x, m.corner_y + (m.y_lower - m.corner_y) * m.profile(u) +
                          m.t_low * std::pow(std::max(0.0, 1 - u * u), kLowerLipTaper)});
  }
  return s;
}

Ellipse lower_lip_sheen(const MouthShape& m) {
  const double top = m.inner_at(0).lower, bottom = top + m.t_low;
  return {{m.w_out * kSheenX, lerp(top, bottom, kSheenDepth)}, m.w_out * kSheenWidth, m.t_low * kSheenHeight};
}

// Hang from the upper lip and end on the lower lip, unless it is tucked behind them.
std::optional<Strip> upper_teeth_of(const MouthShape& m, const FaceLook& L) {
  const double up_h = L.tooth_height * m.teeth;
  if (up_h <= 1e-4 || (m.gap() <= kPartGap && m.tuck <= 0.01)) return std::nullopt;
  Strip s = with_room<Strip>(kMouthSamples);
  for (int i = 0; i < kMouthSamples; ++i) {
    const double x = across(i, kMouthSamples) * std::min(m.w_in, m.teeth_hw);
    const auto inner = m.inner_at(x);
    const double top = inner.upper - kUnderLip;
    const double limit = inner.lower + m.tuck * L.tooth_height;
    s.a.push_back({x, top});
    s.b.push_back({x, std::clamp(top + kUnderLip + up_h * m.teeth_window(x), top, std::max(top, limit))});
  }
  return s;
}

std::optional<Strip> tongue_tip_of(const MouthShape& m, const FaceLook& L) {
  const double tip = smoothstep(kTipFrom, kTipFull, m.tongue);
  if (tip <= 0.01 || m.gap() <= kPartGap) return std::nullopt;
  const double half = std::min(m.w_in, m.teeth_hw) * kTipWidth;
  const double height = (m.gap() + m.tuck * L.tooth_height) * kTipHeight * tip;
  return standing_on_lower_lip(m, half, [&](double x) {
    const double v = x / half;
    return height * std::pow(std::max(0.0, 1 - v * v), kTipRoundness);
  });
}

Strip upper_lip_of(const MouthShape& m, const Strip& inner) {
  Strip s = with_room<Strip>(kMouthSamples);
  for (int i = 0; i < kMouthSamples; ++i) {
    const double u = across(i, kMouthSamples);
    const double x = u * m.w_out;
    const double bow = 1 - kBowDip * std::exp(-std::pow(u / kBowDipWidth, 2)) +
                       kBowPeak * std::exp(-std::pow((std::abs(u) - kBowPeakAt) / kBowPeakWidth, 2));
    s.a.push_back({x, m.corner_y + (m.y_upper - m.corner_y) * m.profile(u) -
                          m.t_up * std::pow(std::max(0.0, 1 - u * u), kUpperLipTaper) * bow});
  }
  s.b = inner.a;
  return s;
}

std::optional<Stroke> lip_line_of(const MouthShape& m, const Strip& inner) {
  const double closed = 1 - smoothstep(0.0, kLineFade, m.gap());
  if (closed <= 0.01) return std::nullopt;
  Stroke s = with_room<Stroke>(kMouthSamples);
  for (int i = 0; i < kMouthSamples; ++i) {
    const double u = across(i, kMouthSamples);
    s.points.push_back({inner.a[i].x * kLineReach, (inner.a[i].y + inner.b[i].y) / 2});
    s.half_widths.push_back(kLineWidth * closed * std::pow(std::max(0.0, 1 - u * u), kLineTaper) + kLineMinWidth);
  }
  return s;
}

std::vector<Stroke> creases_of(const MouthShape& m) {
  const double crease = std::abs(m.corners);
  if (crease <= kCreaseFrom) return {};
  const double up = m.corners > 0 ? 1 : -1;
  std::vector<Stroke> creases;
  for (const Side side : {Side::left, Side::right}) {
    const double sx = sign(side);
    const FPoint p0{sx * (m.w_out + kCreaseGap), m.corner_y};
    const FPoint p3{sx * (m.w_out + kCreaseReach), m.corner_y - kCreaseRise * up};
    Stroke s = with_room<Stroke>(kCreaseSamples);
    for (int i = 0; i < kCreaseSamples; ++i) {
      const double t = i / static_cast<double>(kCreaseSamples - 1);
      s.points.push_back(cubic(p0, {p0.x + sx * kCreaseOut, p0.y}, {p3.x, p3.y + kCreaseBend * up}, p3, t));
      s.half_widths.push_back(kCreaseWidth * std::sin(kPi * (0.15 + 0.7 * t)) * smoothstep(kCreaseFrom, kCreaseFull, crease));
    }
    creases.push_back(std::move(s));
  }
  return creases;
}

}  // namespace

MouthOutlines mouth_outlines(const Pose& pose, const FaceLook& look) {
  const MouthShape m = shape_of(pose, look);
  const Strip inner = inner_edges(m);
  MouthOutlines out;
  if (m.gap() > kOpenGap) out.opening = inner;
  out.tongue = tongue_of(m);
  out.lower_teeth = lower_teeth_of(m, look);
  out.lower_lip = lower_lip_of(m, inner);
  out.lower_lip_highlight = lower_lip_sheen(m);
  out.upper_teeth = upper_teeth_of(m, look);
  out.tongue_tip = tongue_tip_of(m, look);
  out.upper_lip = upper_lip_of(m, inner);
  out.lip_line = lip_line_of(m, inner);
  out.creases = creases_of(m);
  return out;
}

}  // namespace avspeech::display
