#include "client/display/texture_raster.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace avspeech::display {
namespace {

constexpr int kSubpixel = 256;
// Below this doubled area (square pixels) a triangle's map is made from its snapped vertices.
constexpr double kLeastExactArea = 1.0 / 64;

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

// Two pixels mixed, `w` / 256 of `b` (0..256): two channels per multiplication, each in
// 16 bits of its own (a channel's a * (256 - w) + b * w is at most 255 * 256).
std::uint32_t mix(std::uint32_t a, std::uint32_t b, std::uint32_t w) {
  constexpr std::uint32_t kEven = 0x00FF00FF;
  const std::uint32_t keep = 256 - w;
  const std::uint32_t even = (((a & kEven) * keep + (b & kEven) * w) >> 8) & kEven;
  const std::uint32_t odd = ((((a >> 8) & kEven) * keep + ((b >> 8) & kEven) * w)) & ~kEven;
  return even | odd;
}

std::uint32_t pixel_at(const RgbaImage& picture, int x, int y) {
  std::uint32_t v;
  std::memcpy(&v, picture.at(x, y), 4);
  return v;
}

// The picture at (u, v) in 16.16 fixed point, of pixel centres (0 is the first pixel's
// centre), bilinearly; opaque.
std::uint32_t sample(const RgbaImage& picture, std::int64_t u64, std::int64_t v64) {
  const std::int64_t most_u = static_cast<std::int64_t>(picture.width - 1) << 16, most_v = static_cast<std::int64_t>(picture.height - 1) << 16;
  const auto u = static_cast<std::int32_t>(std::clamp<std::int64_t>(u64, 0, most_u));
  const auto v = static_cast<std::int32_t>(std::clamp<std::int64_t>(v64, 0, most_v));
  const int x0 = u >> 16, y0 = v >> 16;
  const int x1 = std::min(x0 + 1, picture.width - 1), y1 = std::min(y0 + 1, picture.height - 1);
  const auto fx = static_cast<std::uint32_t>((u >> 8) & 255), fy = static_cast<std::uint32_t>((v >> 8) & 255);
  const std::uint32_t top = mix(pixel_at(picture, x0, y0), pixel_at(picture, x1, y0), fx);
  const std::uint32_t bottom = mix(pixel_at(picture, x0, y1), pixel_at(picture, x1, y1), fx);
  std::uint8_t bytes[4] = {0, 0, 0, 255};
  std::uint32_t opaque;
  std::memcpy(&opaque, bytes, 4);
  return mix(top, bottom, fy) | opaque;
}

}  // namespace

PixelBox paint_textured_triangle(const Canvas& canvas, const std::array<FPoint, 3>& to_points,
                                 const std::array<FPoint, 3>& from_points, const RgbaImage& picture) {
  // Nothing of a canvas lies further than this, in pixels: beyond it (or not a number) a
  // point is a broken pose, and its triangle is not painted.
  constexpr double kFurthest = 1 << 22;
  for (const FPoint p : to_points)
    if (!(std::abs(p.x) < kFurthest && std::abs(p.y) < kFurthest)) return {};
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
  // The picture's point for a canvas point: u = au x + bu y + cu, v likewise, from the
  // triangle's own vertices (so that a triangle drawn where it lies in the picture is the
  // picture, exactly); for a sliver nearly without area, from the snapped vertices the inside
  // test uses, whose area is not zero.
  double det = (to[1].x - to[0].x) * (to[2].y - to[0].y) - (to[2].x - to[0].x) * (to[1].y - to[0].y);
  if (std::abs(det) < kLeastExactArea) {
    for (int i = 0; i < 3; ++i) to[i] = {static_cast<double>(v[i].x) / kSubpixel, static_cast<double>(v[i].y) / kSubpixel};
    det = static_cast<double>(area) / (kSubpixel * kSubpixel);
  }
  // (a picture's step over 2^20 of its pixels per canvas pixel is no picture: clamped, so that
  // the fixed-point steps below stay in range)
  constexpr double kSteepest = 1 << 20;
  const auto affine = [&](double f0, double f1, double f2, double& a, double& b, double& c) {
    a = std::clamp(((f1 - f0) * (to[2].y - to[0].y) - (f2 - f0) * (to[1].y - to[0].y)) / det, -kSteepest, kSteepest);
    b = std::clamp(((f2 - f0) * (to[1].x - to[0].x) - (f1 - f0) * (to[2].x - to[0].x)) / det, -kSteepest, kSteepest);
    c = f0 - a * to[0].x - b * to[0].y;
  };
  double au, bu, cu, av, bv, cv;
  affine(from[0].x, from[1].x, from[2].x, au, bu, cu);
  affine(from[0].y, from[1].y, from[2].y, av, bv, cv);
  const std::int64_t bias0 = bias(v[1], v[2]), bias1 = bias(v[2], v[0]), bias2 = bias(v[0], v[1]);
  // Along a row each edge function changes by a constant per pixel, and so do u and v.
  const std::int64_t step0 = -(v[2].y - v[1].y) * kSubpixel, step1 = -(v[0].y - v[2].y) * kSubpixel,
                     step2 = -(v[1].y - v[0].y) * kSubpixel;
  constexpr double kFixed = 65536;
  const std::int64_t step_u = std::llround(au * kFixed), step_v = std::llround(av * kFixed);
  // The first pixel of a row an edge lets in, and the last (from the row's start: `e` at
  // box.x0, changing by `step` per pixel), narrowing [first, last].
  const auto narrow = [](std::int64_t e, std::int64_t step, std::int64_t& first, std::int64_t& last) {
    if (step == 0) {
      if (e < 0) last = -1;
    } else if (step > 0) {  // negative up to some pixel, then not
      if (e < 0) first = std::max(first, (-e + step - 1) / step);
    } else if (e < 0) {
      last = -1;
    } else {
      last = std::min(last, e / -step);
    }
  };
  for (int y = box.y0; y < box.y1; ++y) {
    const std::int64_t cy = static_cast<std::int64_t>(y) * kSubpixel + kSubpixel / 2;
    const std::int64_t cx = static_cast<std::int64_t>(box.x0) * kSubpixel + kSubpixel / 2;
    std::int64_t first = 0, last = box.x1 - 1 - box.x0;
    narrow(edge(v[1], v[2], cx, cy) + bias0, step0, first, last);
    narrow(edge(v[2], v[0], cx, cy) + bias1, step1, first, last);
    narrow(edge(v[0], v[1], cx, cy) + bias2, step2, first, last);
    if (first > last) continue;
    std::uint8_t* px = canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch + static_cast<std::size_t>(box.x0 + first) * 4;
    const double centre_y = y + 0.5, first_x = box.x0 + first + 0.5;
    // (less half a pixel: sample() takes pixel centres)
    std::int64_t u = std::llround((au * first_x + bu * centre_y + cu - 0.5) * kFixed);
    std::int64_t v_ = std::llround((av * first_x + bv * centre_y + cv - 0.5) * kFixed);
    for (std::int64_t k = first; k <= last; ++k, px += 4, u += step_u, v_ += step_v) {
      const std::uint32_t pixel = sample(picture, u, v_);
      std::memcpy(px, &pixel, 4);
    }
  }
  return box;
}

}  // namespace avspeech::display
