#include "client/display/texture_raster.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace avspeech::display {
namespace {

constexpr int kSubpixel = 256;

struct FixedPoint {
  std::int64_t x, y;
};

FixedPoint fixed(FPoint p) { return {std::llround(p.x * kSubpixel), std::llround(p.y * kSubpixel)}; }

// Positive inside for a triangle of positive doubled_area (y down).
std::int64_t edge(FixedPoint a, FixedPoint b, std::int64_t x, std::int64_t y) {
  return (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
}

// An edge on the triangle's top (horizontal, the rest below) or its left side owns the
// centres that lie exactly on it; any other edge leaves them to the neighbour.
std::int64_t bias(FixedPoint a, FixedPoint b) {
  const std::int64_t dx = b.x - a.x, dy = b.y - a.y;
  return (dy == 0 && dx > 0) || dy < 0 ? 0 : -1;
}

// The picture at (u, v) (its pixels, 0,0 the top left corner), bilinearly, as 4 bytes.
std::uint32_t sample(const RgbaImage& picture, double u, double v) {
  const double x = std::clamp(u - 0.5, 0.0, picture.width - 1.0), y = std::clamp(v - 0.5, 0.0, picture.height - 1.0);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, picture.width - 1), y1 = std::min(y0 + 1, picture.height - 1);
  const int fx = static_cast<int>((x - x0) * 256 + 0.5), fy = static_cast<int>((y - y0) * 256 + 0.5);
  const std::uint8_t *a = picture.at(x0, y0), *b = picture.at(x1, y0), *c = picture.at(x0, y1), *d = picture.at(x1, y1);
  std::uint8_t out[4];
  for (int k = 0; k < 3; ++k) {
    const int top = a[k] * (256 - fx) + b[k] * fx, bottom = c[k] * (256 - fx) + d[k] * fx;
    out[k] = static_cast<std::uint8_t>((top * (256 - fy) + bottom * fy + (1 << 15)) >> 16);
  }
  out[3] = 255;
  std::uint32_t pixel;
  std::memcpy(&pixel, out, 4);
  return pixel;
}

}  // namespace

PixelBox paint_textured_triangle(const Canvas& canvas, const std::array<FPoint, 3>& to_points,
                                 const std::array<FPoint, 3>& from_points, const RgbaImage& picture) {
  std::array<FPoint, 3> to = to_points, from = from_points;
  std::array<FixedPoint, 3> v{fixed(to[0]), fixed(to[1]), fixed(to[2])};
  std::int64_t area = edge(v[0], v[1], v[2].x, v[2].y);
  if (area == 0) return {};
  if (area < 0) {
    std::swap(v[1], v[2]);
    std::swap(to[1], to[2]);
    std::swap(from[1], from[2]);
    area = -area;
  }
  const auto pixel_of = [](std::int64_t fixed_coordinate) { return static_cast<int>(fixed_coordinate >> 8); };
  const PixelBox box{std::max(0, pixel_of(std::min({v[0].x, v[1].x, v[2].x}))),
                     std::max(0, pixel_of(std::min({v[0].y, v[1].y, v[2].y}))),
                     std::min(canvas.width, pixel_of(std::max({v[0].x, v[1].x, v[2].x})) + 1),
                     std::min(canvas.height, pixel_of(std::max({v[0].y, v[1].y, v[2].y})) + 1)};
  if (box.empty()) return {};
  // The picture's point for a canvas point: u = au x + bu y + cu, v likewise.
  const double det = (to[1].x - to[0].x) * (to[2].y - to[0].y) - (to[2].x - to[0].x) * (to[1].y - to[0].y);
  const auto affine = [&](double f0, double f1, double f2, double& a, double& b, double& c) {
    a = ((f1 - f0) * (to[2].y - to[0].y) - (f2 - f0) * (to[1].y - to[0].y)) / det;
    b = ((f2 - f0) * (to[1].x - to[0].x) - (f1 - f0) * (to[2].x - to[0].x)) / det;
    c = f0 - a * to[0].x - b * to[0].y;
  };
  double au, bu, cu, av, bv, cv;
  affine(from[0].x, from[1].x, from[2].x, au, bu, cu);
  affine(from[0].y, from[1].y, from[2].y, av, bv, cv);
  const std::int64_t bias0 = bias(v[1], v[2]), bias1 = bias(v[2], v[0]), bias2 = bias(v[0], v[1]);
  for (int y = box.y0; y < box.y1; ++y) {
    const std::int64_t cy = static_cast<std::int64_t>(y) * kSubpixel + kSubpixel / 2;
    std::uint8_t* row = canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch;
    const double centre_y = y + 0.5;
    for (int x = box.x0; x < box.x1; ++x) {
      const std::int64_t cx = static_cast<std::int64_t>(x) * kSubpixel + kSubpixel / 2;
      if (edge(v[1], v[2], cx, cy) + bias0 < 0 || edge(v[2], v[0], cx, cy) + bias1 < 0 ||
          edge(v[0], v[1], cx, cy) + bias2 < 0)
        continue;
      const double centre_x = x + 0.5;
      const std::uint32_t pixel = sample(picture, au * centre_x + bu * centre_y + cu, av * centre_x + bv * centre_y + cv);
      std::memcpy(row + static_cast<std::size_t>(x) * 4, &pixel, 4);
    }
  }
  return box;
}

}  // namespace avspeech::display
