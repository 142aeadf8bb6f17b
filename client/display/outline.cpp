#include "client/display/outline.hpp"

#include <algorithm>
#include <cmath>

namespace avspeech::display {

Strip first_cells(const Strip& s, std::size_t cells) {
  const std::size_t n = std::min({cells + 1, s.a.size(), s.b.size()});
  return {Contour(s.a.begin(), s.a.begin() + static_cast<std::ptrdiff_t>(n)),
          Contour(s.b.begin(), s.b.begin() + static_cast<std::ptrdiff_t>(n))};
}

Strip last_cells(const Strip& s, std::size_t cells) {
  const std::size_t n = std::min({cells + 1, s.a.size(), s.b.size()});
  return {Contour(s.a.end() - static_cast<std::ptrdiff_t>(n), s.a.end()),
          Contour(s.b.end() - static_cast<std::ptrdiff_t>(n), s.b.end())};
}

namespace {

// `pts` moved by `by` along their normals, to the left of the direction of travel (up for a
// contour running left to right, with y down) when `side` is +1, to the right when -1.
Contour offset(const Contour& pts, double by, double side) {
  Contour out;
  out.reserve(pts.size());
  const std::size_t n = pts.size();
  for (std::size_t i = 0; i < n; ++i) {
    const FPoint& p0 = pts[i > 0 ? i - 1 : 0];
    const FPoint& p1 = pts[i + 1 < n ? i + 1 : n - 1];
    double tx = p1.x - p0.x, ty = p1.y - p0.y;
    const double len = std::hypot(tx, ty);
    if (len > 0) tx /= len, ty /= len;
    out.push_back({pts[i].x + side * ty * by, pts[i].y - side * tx * by});
  }
  return out;
}

// How far to move pts[i] vertically to move it `by` across its contour.
double vertical_for(const Contour& pts, std::size_t i, double by) {
  const std::size_t n = pts.size();
  const FPoint& p0 = pts[i > 0 ? i - 1 : 0];
  const FPoint& p1 = pts[i + 1 < n ? i + 1 : n - 1];
  const double dx = p1.x - p0.x, dy = p1.y - p0.y;
  return dx != 0 ? by * std::hypot(dx, dy) / std::abs(dx) : by * 1e6;
}

}  // namespace

Strip shrunk(const Strip& s, double by) {
  Strip out = s;
  const std::size_t n = std::min(s.a.size(), s.b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double top = s.a[i].y + vertical_for(s.a, i, by), bottom = s.b[i].y - vertical_for(s.b, i, by);
    const double middle = (s.a[i].y + s.b[i].y) / 2;
    out.a[i].y = top < bottom ? top : middle;
    out.b[i].y = top < bottom ? bottom : middle;
  }
  return out;
}

Strip grown(const Strip& s, double by) { return {offset(s.a, by, +1), offset(s.b, by, -1)}; }

}  // namespace avspeech::display
