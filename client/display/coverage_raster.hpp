#pragma once
// Paints filled shapes into RGBA32 pixels on the CPU, anti-aliased by exact coverage: a
// scanline rasterizer computes, for every pixel, the share of its area a shape covers
// (signed-area accumulation, non-zero winding), so edges are smooth without supersampling
// and look the same on every SDL renderer.
//
// Shapes are given in the caller's units and mapped to pixels by a Placement; each one is
// painted at once, over what is already there.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "client/display/face_look.hpp"
#include "client/display/head_projection.hpp"
#include "client/display/outline.hpp"

namespace avspeech::display {

// Where shapes go: a point p lands on the pixel (cx + p.x * scale, cy + p.y * scale).
struct Placement {
  double cx = 0, cy = 0, scale = 1;
};

// RGBA32 pixels (bytes R, G, B, A), rows of `pitch` bytes; painted pixels stay opaque.
struct Canvas {
  std::uint8_t* pixels = nullptr;
  int pitch = 0, width = 0, height = 0;
  friend bool operator==(const Canvas&, const Canvas&) = default;
};

// Pixels [x0, x1) x [y0, y1); empty when x0 >= x1 or y0 >= y1.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x0 >= x1 || y0 >= y1; }
  // The smallest box holding both.
  PixelBox& operator|=(const PixelBox& o);
};

class CoverageRaster {
 public:
  CoverageRaster();

  // Where the following shapes go, until the next call. The pixels must stay valid meanwhile.
  void set_target(const Canvas& canvas, const Placement& place);
  const Canvas& canvas() const { return canvas_; }
  const Placement& placement() const { return place_; }
  // Every following shape's points go through `projection` (the head's turn) before the
  // placement, until the next call; straight ahead by default.
  void set_projection(const HeadProjection& projection) { projection_ = projection; }

  // On by default; off paints every pixel in the colour of the shape covering its centre
  // (for comparisons and tests).
  void set_antialiasing(bool on) { antialias_ = on; }
  bool antialiasing() const { return antialias_; }
  // How edges are smoothed, for benchmark reports.
  std::string antialiasing_method() const;

  // A box holding every pixel painted since the last forget_painted(): what a frame changed.
  const PixelBox& painted() const { return painted_; }
  void forget_painted() { painted_ = {}; }

  // Every pixel of the canvas, opaque.
  void fill(Rgba colour);
  void fill_ellipse(FPoint c, double rx, double ry, Rgba colour);
  // Colour and opacity change linearly with the elliptical radius, from `inner` at the centre
  // to `outer` at the outline: soft shapes that need no edge.
  void fill_radial(FPoint c, double rx, double ry, Rgba inner, Rgba outer);
  void fill_convex(std::span<const FPoint> pts, Rgba colour);
  // The area between two contours sampled at matching points (a[i] across from b[i]).
  void fill_strip(std::span<const FPoint> a, std::span<const FPoint> b, Rgba colour);
  // The area between two closed contours, `inner` inside `outer`, whatever their windings.
  void fill_ring(std::span<const FPoint> inner, std::span<const FPoint> outer, Rgba colour);
  // A line through `pts`, half_widths[i] either side of pts[i].
  void stroke(std::span<const FPoint> pts, std::span<const double> half_widths, Rgba colour);

  // The same for the outlines' value types.
  void fill(const Strip& s, Rgba colour) { fill_strip(s.a, s.b, colour); }
  void fill(const Ring& r, Rgba colour) { fill_ring(r.inner, r.outer, colour); }
  void fill(const Ellipse& e, Rgba colour) { fill_ellipse(e.centre, e.rx, e.ry, colour); }
  void fill_radial(const Ellipse& e, Rgba inner, Rgba outer) { fill_radial(e.centre, e.rx, e.ry, inner, outer); }
  void stroke(const Stroke& s, Rgba colour) { stroke(s.points, s.half_widths, colour); }

 private:
  FPoint to_pixels(FPoint q) const;
  // the path being filled: closed contours in pixels
  void add_contour(std::span<const FPoint> pts, bool reversed = false) {
    add_points(pts, reversed);
    end_contour();
  }
  // `pts` in pixels (last to first if `reversed`) after the contour's points so far.
  void add_points(std::span<const FPoint> pts, bool reversed = false);
  // The contour's last point joins its first; the next point starts another.
  void end_contour() { ends_.push_back(path_.size()); }
  void fill_path(Rgba colour);
  // Paints the rows of the path's box from the coverage deltas, and leaves coverage_ zero.
  void paint_coverage(const PixelBox& box, int stride, Rgba colour);

  Canvas canvas_;
  Placement place_;
  HeadProjection projection_;
  bool antialias_ = true;
  PixelBox painted_;

  // reused between shapes
  std::vector<FPoint> path_;        // every contour's points, in pixels
  std::vector<std::size_t> ends_;   // where each contour ends in path_
  std::vector<float> coverage_;     // per-cell coverage deltas over the path's box; zero between shapes
  // One bit per cell of coverage_, set for the cells an edge changed (rows of whole words):
  // all other cells are zero, so a row's coverage is constant between the marked cells and
  // only they are read (and zeroed again) when the row is painted. Zero between shapes.
  std::vector<std::uint64_t> changed_;
  std::vector<FPoint> outline_;     // an ellipse's or a stroke's outline (both sides), before mapping
};

}  // namespace avspeech::display
