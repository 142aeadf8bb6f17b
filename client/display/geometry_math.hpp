#pragma once
// The small pieces of arithmetic the face's geometry is written in.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "client/display/outline.hpp"

namespace avspeech::display {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kRadiansPerDegree = kPi / 180;
// Face units are the head's height: its outline's half-height is this.
inline constexpr double kHeadHalfHeight = 0.5;

inline double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }
inline double lerp(double a, double b, double t) { return a + (b - a) * t; }
// 0 below e0, 1 above e1, a smooth S between.
inline double smoothstep(double e0, double e1, double x) {
  const double t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}

// The cubic Bezier curve through p0 and p3 pulled towards p1 and p2, at t in [0, 1].
inline FPoint cubic(FPoint p0, FPoint p1, FPoint p2, FPoint p3, double t) {
  const double u = 1 - t;
  const double a = u * u * u, b = 3 * u * u * t, c = 3 * u * t * t, d = t * t * t;
  return {a * p0.x + b * p1.x + c * p2.x + d * p3.x, a * p0.y + b * p1.y + c * p2.y + d * p3.y};
}

// Sample i of n along [-1, 1], denser towards the ends, where contours across a feature
// (an eye, the mouth) curve most.
inline double across(int i, int n) { return -std::cos(kPi * i / (n - 1)); }

}  // namespace avspeech::display
