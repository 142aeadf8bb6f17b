#include "client/display/head_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "client/display/geometry_math.hpp"

namespace avspeech::display {
namespace {

using animation::PoseParam;

// The neck: from under the head (y 0.25) to below the shoulders (0.9), widening by this share.
constexpr double kNeckTop = 0.25, kNeckBottom = 0.9, kNeckFlare = 0.12;
// The shirt: an ellipse whose top is shoulders_y.
constexpr double kShirtHalfWidth = 0.66, kShirtHalfHeight = 0.42, kNeckBaseHalfHeight = 0.06, kNeckBaseDrop = 0.004;

// The hair behind the head ends in rounded points this far (radians) below the horizontal,
// a little above the head's own outline.
constexpr int kHairRows = 40;
constexpr double kHairEnd = 0.42, kHairRaise = 0.012;
// The sheen: an arc over the crown's left side, inside the outline.
constexpr int kHairSheenSamples = 24;
constexpr double kHairSheenFrom = 1.22, kHairSheenSpan = 0.36;
constexpr double kHairSheenInset = 0.03, kHairSheenInsetY = 0.005, kHairSheenRaise = 0.01;
constexpr double kHairSheenWidth = 0.012;
// The ears sit just inside the head's outline; their inner part a little further out and down.
constexpr double kEarInset = 0.004, kEarInnerOut = 0.012, kEarInnerDown = 0.004;
constexpr double kEarInnerWidth = 0.5, kEarInnerHeight = 0.62;

// The chin's shadow: a little above the chin, this wide (in neck half-widths) and tall.
constexpr double kShadowRaise = 0.01, kShadowWidth = 1.3, kShadowHalfHeight = 0.09;

// The head: an egg, fuller than an ellipse at the cheeks below the eyes, then a rounded chin.
constexpr int kHeadRows = 64;
constexpr double kCheekFullness = 0.3;
// The fringe: the part of the head above a side-swept hairline, which rises towards the
// temples (u^2), slopes to the viewer's right and dips in a curl left of the middle.
constexpr int kFringeSamples = 48;
constexpr double kFringeOut = 0.006, kFringeUp = 0.012;
constexpr double kHairlineRise = 0.19, kHairlineSlope = 0.035, kCurlDepth = 0.03, kCurlAt = -0.35, kCurlWidth = 0.3;
// The cheeks' blush, below and outside the eyes.
constexpr double kCheekX = 0.205, kCheekY = 0.145, kCheekHalfWidth = 0.075, kCheekHalfHeight = 0.048;

}  // namespace

BodyOutlines body_outlines(const FaceLook& L) {
  const double nw = L.neck_half_width;
  BodyOutlines b;
  b.neck = {{-nw, kNeckTop}, {nw, kNeckTop}, {nw * (1 + kNeckFlare), kNeckBottom}, {-nw * (1 + kNeckFlare), kNeckBottom}};
  b.shirt = {{0, L.shoulders_y + kShirtHalfHeight}, kShirtHalfWidth, kShirtHalfHeight};
  const double neck_at_shoulders = nw * (1 + kNeckFlare * (L.shoulders_y - kNeckTop) / (kNeckBottom - kNeckTop));
  b.neck_base = {{0, L.shoulders_y + kNeckBaseDrop}, neck_at_shoulders, kNeckBaseHalfHeight};
  return b;
}

HairOutlines hair_outlines(const FaceLook& L) {
  const double rx = L.head_half_width, ry = kHeadHalfHeight;
  HairOutlines h;
  h.behind = with_room<Strip>(kHairRows + 1);
  h.sheen = with_room<Stroke>(kHairSheenSamples);
  const double hx = rx + L.hair_volume, hy = ry + L.hair_volume;
  for (int i = 0; i <= kHairRows; ++i) {
    const double t = -kPi / 2 + (kPi / 2 + kHairEnd) * i / kHairRows;
    const double x = hx * std::cos(t), y = hy * std::sin(t) - kHairRaise;
    h.behind.a.push_back({-x, y});
    h.behind.b.push_back({x, y});
  }
  for (int i = 0; i < kHairSheenSamples; ++i) {
    const double t = kPi * (kHairSheenFrom + kHairSheenSpan * i / (kHairSheenSamples - 1));
    h.sheen.points.push_back({(rx - kHairSheenInset) * std::cos(t), (ry - kHairSheenInsetY) * std::sin(t) - kHairSheenRaise});
    h.sheen.half_widths.push_back(kHairSheenWidth * std::sin(kPi * i / (kHairSheenSamples - 1)));
  }
  for (const Side side : {Side::left, Side::right}) {
    const double s = sign(side);
    const FPoint c{s * (rx - kEarInset), L.ear_y};
    h.ears[side == Side::left ? 0 : 1] = {
        {c, L.ear_half_width, L.ear_half_height},
        {{c.x + s * kEarInnerOut, c.y + kEarInnerDown}, L.ear_half_width * kEarInnerWidth, L.ear_half_height * kEarInnerHeight}};
  }
  return h;
}

Ellipse chin_shadow(const animation::Pose& pose, const FaceLook& L) {
  const double chin = clamp01(pose[PoseParam::jaw]) * L.chin_drop;
  return {{0, kHeadHalfHeight + chin - kShadowRaise}, L.neck_half_width * kShadowWidth, kShadowHalfHeight};
}

bool chin_shadow_clear_of_hair(const FaceLook& L, double margin) {
  const double shadow_top = kHeadHalfHeight - kShadowRaise - kShadowHalfHeight;  // with the jaw closed
  const double hair_bottom = (kHeadHalfHeight + L.hair_volume) * std::sin(kHairEnd) - kHairRaise;
  const double ear_bottom = L.ear_y + kEarInnerDown + L.ear_half_height;
  return shadow_top > std::max(hair_bottom, ear_bottom) + margin;
}

HeadOutlines head_outlines(const animation::Pose& pose, const FaceLook& L) {
  const double rx = L.head_half_width, ry = kHeadHalfHeight;
  const double chin = clamp01(pose[PoseParam::jaw]) * L.chin_drop;
  HeadOutlines h;
  h.outline = with_room<Strip>(kHeadRows + 1);
  h.fringe = with_room<Strip>(kFringeSamples + 1);
  for (int i = 0; i <= kHeadRows; ++i) {
    const double t = -kPi / 2 + kPi * i / kHeadRows;
    const double s = std::sin(t), c = std::cos(t);
    const double low = std::max(0.0, s);
    // the chin follows the jaw
    const double x = rx * std::pow(c, 1 - kCheekFullness * low) * (1 - L.chin_taper * low * low);
    const double y = ry * s + chin * low * low * low;
    h.outline.a.push_back({-x, y});
    h.outline.b.push_back({x, y});
  }
  for (int i = 0; i <= kFringeSamples; ++i) {
    const double t = kPi + kPi * i / kFringeSamples;
    const FPoint top{(rx + kFringeOut) * std::cos(t), (ry + kFringeUp) * std::sin(t)};
    const double u = top.x / rx;
    const double hairline = L.hairline + kHairlineRise * u * u - kHairlineSlope * u +
                            kCurlDepth * std::exp(-std::pow((u - kCurlAt) / kCurlWidth, 2));
    h.fringe.a.push_back(top);
    h.fringe.b.push_back({top.x, std::max(top.y, hairline)});
  }
  for (const Side side : {Side::left, Side::right})
    h.cheeks[side == Side::left ? 0 : 1] = {{sign(side) * kCheekX, kCheekY}, kCheekHalfWidth, kCheekHalfHeight};
  return h;
}

}  // namespace avspeech::display
