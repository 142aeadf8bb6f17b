#pragma once
// What the face is drawn from: outlines as plain values, in face units (see face_look.hpp).
// The geometry functions (head_geometry, eye_geometry, brow_geometry, nose_geometry,
// mouth_geometry) make them from a Pose and a FaceLook, without pixels; FaceRenderer fills
// and strokes them through a CoverageRaster.
#include <cstddef>
#include <vector>

namespace avspeech::display {

struct FPoint {
  double x = 0, y = 0;
  friend bool operator==(const FPoint&, const FPoint&) = default;
};

using Contour = std::vector<FPoint>;

// The area between two contours sampled at matching points: a[i] lies across from b[i].
struct Strip {
  Contour a, b;
};

// A line through `points`, half_widths[i] either side of points[i].
struct Stroke {
  Contour points;
  std::vector<double> half_widths;
};

// An empty Strip or Stroke with room for n points (outlines are built point by point,
// dozens a frame: one allocation each rather than one per doubling).
inline void reserve(Strip& s, std::size_t n) {
  s.a.reserve(n);
  s.b.reserve(n);
}
inline void reserve(Stroke& s, std::size_t n) {
  s.points.reserve(n);
  s.half_widths.reserve(n);
}
template <typename Outline>
Outline with_room(std::size_t n) {
  Outline o;
  reserve(o, n);
  return o;
}

struct Ellipse {
  FPoint centre;
  double rx = 0, ry = 0;
};

// The area between two closed contours of as many points.
struct Ring {
  Contour inner, outer;
};

// Which of two mirrored features, as the viewer sees them: the sign of its x.
enum class Side { left, right };
inline double sign(Side s) { return s == Side::left ? -1.0 : 1.0; }

// The first `cells` + 1 points of both contours (the strip's first `cells` cells), or the
// last ones: a strip's ends.
Strip first_cells(const Strip& s, std::size_t cells);
Strip last_cells(const Strip& s, std::size_t cells);

// A strip whose contours run left to right, a above b, grown by `by` all round: every point
// moved that far along its contour's normal, a's up and b's down (at the ends, where the
// contours meet and run up and down, that is outwards).
Strip grown(const Strip& s, double by);

// A strip whose a[i] lies straight above b[i], shrunk by `by` from both contours: each point
// moved vertically as far as makes `by` across its contour's slope, the two meeting half way
// where the strip is thinner than that.
Strip shrunk(const Strip& s, double by);

}  // namespace avspeech::display
