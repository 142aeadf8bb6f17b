// The face's rasterizer (client/display/coverage_raster.hpp) on shapes whose areas are known:
// the coverage it paints adds up to the shape's area, a ring leaves its hole unpainted whatever
// its contours' sizes and windings, and runs of every length are painted whole.
// ctest-labels: unit;display
// ctest-link: avspeech_face_paint
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "client/display/coverage_raster.hpp"

using namespace avspeech::display;

namespace {

constexpr Rgba kBlack{0, 0, 0, 255};
constexpr Rgba kWhite{255, 255, 255, 255};

// A black canvas of w x h pixels with a raster painting on it, one face unit a pixel.
struct Target {
  int w, h;
  std::vector<std::uint8_t> pixels;
  CoverageRaster raster;
  Target(int width, int height) : w(width), h(height), pixels(static_cast<std::size_t>(width * height * 4)) {
    raster.set_target({pixels.data(), w * 4, w, h}, {0, 0, 1});
    raster.fill(kBlack);
  }
  // The area painted white, in pixels: each pixel's red channel is its covered share.
  double white_area() const {
    double sum = 0;
    for (std::size_t i = 0; i < pixels.size(); i += 4) sum += pixels[i] / 255.0;
    return sum;
  }
  std::uint8_t red(int x, int y) const { return pixels[static_cast<std::size_t>((y * w + x) * 4)]; }
};

std::vector<FPoint> polygon(FPoint centre, double radius, int corners, double turn) {
  std::vector<FPoint> out;
  for (int i = 0; i < corners; ++i) {
    const double t = turn + 2 * std::numbers::pi * i / corners;
    out.push_back({centre.x + radius * std::cos(t), centre.y + radius * std::sin(t)});
  }
  return out;
}

double polygon_area(double radius, int corners) {
  return corners * radius * radius * std::sin(2 * std::numbers::pi / corners) / 2;
}

}  // namespace

TEST_CASE("a polygon's painted coverage adds up to its area, at any angle and offset") {
  for (const int corners : {3, 4, 7, 64})
    for (const double turn : {0.0, 0.1, 0.7854, 1.3})
      for (const double offset : {0.0, 0.25, 0.5, 0.9}) {
        Target t(64, 64);
        t.raster.fill_convex(polygon({31.3 + offset, 30.7 + offset}, 20.4, corners, turn), kWhite);
        INFO(corners << " corners, turned " << turn << ", offset " << offset);
        // Each pixel's share is rounded to 1/256 of its colour, half a step at most.
        CHECK(t.white_area() == Approx(polygon_area(20.4, corners)).margin(0.2 + 0.002 * polygon_area(20.4, corners)));
      }
}

TEST_CASE("edges steep and shallow, inside a pixel and across many, give the same area") {
  // A thin sliver from nearly vertical to nearly horizontal: every edge case of a row.
  for (const double dx : {0.0, 0.05, 0.4, 0.99, 1.0, 2.5, 17.0, 40.0}) {
    Target t(64, 64);
    const std::vector<FPoint> quad{{10.2, 5.3}, {10.2 + dx, 50.6}, {20.7 + dx, 50.6}, {20.7, 5.3}};
    t.raster.fill_convex(quad, kWhite);
    INFO("slant " << dx);
    CHECK(t.white_area() == Approx(10.5 * 45.3).margin(0.5));
  }
}

TEST_CASE("a ring leaves its hole unpainted, whatever its contours' sizes and windings") {
  for (const bool reverse_inner : {false, true}) {
    Target t(96, 96);
    std::vector<FPoint> outer = polygon({48, 48}, 40, 80, 0.05), inner = polygon({48.4, 47.6}, 20, 37, 0.3);
    if (reverse_inner) std::reverse(inner.begin(), inner.end());
    t.raster.fill_ring(inner, outer, kWhite);
    INFO("inner reversed: " << reverse_inner);
    CHECK(t.white_area() == Approx(polygon_area(40, 80) - polygon_area(20, 37)).margin(2.0));
    CHECK(t.red(48, 48) == 0);   // the hole
    CHECK(t.red(48, 18) == 255);  // the ring
    CHECK(t.red(2, 2) == 0);     // outside
  }
}

TEST_CASE("runs of every length inside a shape are painted whole") {
  // A triangle whose rows hold 0 to about 60 fully covered pixels.
  Target t(80, 70);
  t.raster.fill_convex(std::vector<FPoint>{{5, 2}, {5, 66}, {70, 66}}, kWhite);
  int whole = 0;
  for (int y = 3; y < 65; ++y) {
    // Pixel x is whole where the hypotenuse x = 5 + (y - 2) * 65 / 64 lies beyond x + 1.
    const double edge = 5 + (y - 2) * 65.0 / 64;
    for (int x = 6; x + 1 < edge; ++x) {
      INFO("row " << y << ", pixel " << x);
      REQUIRE(t.red(x, y) == 255);
      ++whole;
    }
  }
  CHECK(whole > 1800);  // rows of 0 to 61 whole pixels: every run length from 0 to past 8 x 7
}

TEST_CASE("a shape partly off the canvas paints what is on it, and nothing wraps") {
  Target t(40, 30);
  // A square from (-10, -8) to (20, 50): the canvas holds x 0..20, y 0..30 of it.
  t.raster.fill_convex(std::vector<FPoint>{{-10, -8}, {20, -8}, {20, 50}, {-10, 50}}, kWhite);
  CHECK(t.white_area() == Approx(20.0 * 30.0).margin(0.5));
  CHECK(t.red(0, 0) == 255);
  CHECK(t.red(19, 29) == 255);
  CHECK(t.red(20, 15) == 0);
  CHECK(t.red(39, 0) == 0);
}
