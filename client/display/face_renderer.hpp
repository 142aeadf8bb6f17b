#pragma once
// A 2D parametric face for a given Pose, at any output size.
//
// The face is painted on the CPU at the output resolution by a scanline rasterizer that
// computes, for every pixel, the exact share of its area each shape covers (signed-area
// accumulation, non-zero winding): edges are anti-aliased analytically, without
// supersampling, and look the same on every SDL renderer. The parts of the face that no pose
// moves (background, neck, shirt, hair, ears) are painted once per size into a cached layer
// that each frame starts from.
//
// Drawing order (back to front): background, shirt, neck, ears, hair, head, cheeks, eyes
// (white, iris, pupil, skin mask, lids, lashes), brows, nose, mouth (cavity, tongue, lower
// teeth, lower lip, upper teeth, upper lip, lip line).
#include <SDL.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "client/display/face_look.hpp"
#include "client/display/sdl.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

struct FPoint {
  double x = 0, y = 0;
};

class FaceRenderer {
 public:
  explicit FaceRenderer(FaceLook look = {});

  const FaceLook& look() const { return look_; }
  // validate()s the look first.
  void set_look(const FaceLook& look);

  // On by default; off paints every pixel in the colour of the shape covering its centre
  // (for comparisons and tests).
  void set_antialiasing(bool on);
  bool antialiasing() const { return antialias_; }
  // How edges are smoothed, for benchmark reports.
  std::string antialiasing_method() const;

  // Draws the face for `pose` (clamped to the parameter ranges) into the rectangle
  // (0, 0, width, height) of the renderer's current target, covering it completely: painted
  // into a frame of our own, then copied through a streaming texture, which is re-created
  // only when the size or the renderer changes. Throws sdl::Error when SDL fails.
  void draw(SDL_Renderer* renderer, const animation::Pose& pose, int width, int height);

  // Paints the face for `pose` over the whole surface, straight into its pixels when it is
  // SDL_PIXELFORMAT_RGBA32 (the surfaces of sdl::create_rgba_surface), through a frame of our
  // own otherwise. A renderer drawing into the surface must have been flushed.
  void draw_into(SDL_Surface* surface, const animation::Pose& pose);

  // Where the face goes in an output: the head centre and how many pixels a face unit is.
  struct Placement {
    double cx = 0, cy = 0, scale = 1;
  };
  Placement placement(int width, int height) const;

 private:
  // RGBA32 pixels being painted, with the face-unit to pixel mapping of the current draw.
  struct Canvas {
    std::uint8_t* pixels = nullptr;
    int pitch = 0, width = 0, height = 0;
    Placement place;
  };

  void paint(const Canvas& canvas, const animation::Pose& pose);
  // The layer no pose changes, painted into the cache for this size when needed.
  void paint_unchanging(const Canvas& canvas);
  bool hair_and_ears_unchanging() const;

  // primitives, in face units, painted at once into canvas_
  void fill_ellipse(FPoint c, double rx, double ry, Rgba colour);
  void fill_radial(FPoint c, double rx, double ry, Rgba inner, Rgba outer);
  void fill_convex(std::span<const FPoint> pts, Rgba colour);
  void fill_strip(std::span<const FPoint> a, std::span<const FPoint> b, Rgba colour);
  void fill_ring(std::span<const FPoint> inner, std::span<const FPoint> outer, Rgba colour);
  void stroke(std::span<const FPoint> pts, std::span<const double> half_widths, Rgba colour);

  // the path being filled: closed contours in pixels
  void add_contour(std::span<const FPoint> pts, bool reversed = false);
  void fill_path(Rgba colour);
  void accumulate_edge(double ax, double ay, double bx, double by, int stride, int rows, double max_x);

  void paint_neck_and_shirt();
  void paint_hair_and_ears();
  void paint_chin_shadow(const animation::Pose& pose);
  void paint_head(const animation::Pose& pose);
  void paint_eye(const animation::Pose& pose, double side);
  void paint_brow(const animation::Pose& pose, double side);
  void paint_nose();
  void paint_mouth(const animation::Pose& pose);

  FaceLook look_;
  bool antialias_ = true;
  Canvas canvas_;

  // reused between frames
  std::vector<FPoint> path_;        // every contour's points, in pixels
  std::vector<std::size_t> ends_;   // where each contour ends in path_
  std::vector<float> coverage_;     // per-cell coverage deltas over the path's bounding box
  std::vector<FPoint> a_, b_, c_, d_, e_;
  std::vector<double> w_;

  // the unchanging layer, for one size (empty: paint it again)
  std::vector<std::uint8_t> unchanging_;
  int unchanging_width_ = 0, unchanging_height_ = 0;

  // draw(): our frame and the texture it goes through
  sdl::SurfacePtr frame_;
  sdl::TexturePtr texture_;
  SDL_Renderer* texture_for_ = nullptr;
  int texture_width_ = 0, texture_height_ = 0;
};

// Renders faces without a window: the face painted into an RGBA surface, with a software
// renderer on the same surface for overlays. Needs no SDL video subsystem.
class OffscreenFace {
 public:
  OffscreenFace(int width, int height, FaceLook look = {});

  // Renders `pose`; the result stays available through pixels()/surface()/save_png().
  void render(const animation::Pose& pose);
  // The same, then `overlay(renderer, width, height)` draws on top before the frame is done.
  void render(const animation::Pose& pose, const std::function<void(SDL_Renderer*, int, int)>& overlay);

  int width() const { return surface_->w; }
  int height() const { return surface_->h; }
  // RGBA bytes (R, G, B, A per pixel), rows of pitch() bytes.
  std::span<const std::uint8_t> pixels() const;
  int pitch() const { return surface_->pitch; }
  Rgba pixel(int x, int y) const;
  SDL_Surface* surface() const { return surface_.get(); }
  FaceRenderer& renderer() { return face_; }

  void save_png(const std::filesystem::path& path) const;

 private:
  sdl::SurfacePtr surface_;
  sdl::RendererPtr renderer_;
  FaceRenderer face_;
};

}  // namespace avspeech::display
