#include "client/display/nose_geometry.hpp"

#include <cmath>

#include "client/display/geometry_math.hpp"

namespace avspeech::display {
namespace {

constexpr int kSamples = 14;
// Every stroke is thickest in its middle and this share as thick at its ends.
constexpr double kEndWidth = 0.35;

// A cubic curve as a stroke of `width` at its middle.
Stroke curve(FPoint p0, FPoint p1, FPoint p2, FPoint p3, double width) {
  Stroke s = with_room<Stroke>(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    const double t = static_cast<double>(i) / (kSamples - 1);
    s.points.push_back(cubic(p0, p1, p2, p3, t));
    s.half_widths.push_back(width * (kEndWidth + (1 - kEndWidth) * std::sin(kPi * t)));
  }
  return s;
}

}  // namespace

// The control points are the drawing itself: offsets from the nose's height (nose_y) and,
// for the wings and the tip, shares of its half-width.
NoseOutlines nose_outlines(const FaceLook& L) {
  const double ny = L.nose_y, hw = L.nose_width / 2;
  NoseOutlines n;
  n.bridge_shadow = curve({-0.022, ny - 0.085}, {-0.026, ny - 0.06}, {-0.032, ny - 0.035}, {-0.034, ny - 0.02}, 0.0028);
  for (const Side side : {Side::left, Side::right}) {
    const double s = sign(side);
    n.wings[side == Side::left ? 0 : 1] = curve({s * hw * 0.82, ny - 0.022}, {s * hw * 1.12, ny - 0.008},
                                                {s * hw * 1.02, ny + 0.010}, {s * hw * 0.55, ny + 0.007}, 0.0034);
  }
  n.tip = curve({-hw * 0.42, ny + 0.010}, {-hw * 0.2, ny + 0.019}, {hw * 0.2, ny + 0.019}, {hw * 0.42, ny + 0.010}, 0.0032);
  return n;
}

}  // namespace avspeech::display
