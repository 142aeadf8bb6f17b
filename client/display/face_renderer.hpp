#pragma once
// A 2D parametric face drawn with SDL_RenderGeometry for a given Pose, at any output size.
//
// Anti-aliasing is by supersampling: the face is drawn into a render-target texture at 4x (or
// 2x for large outputs) the output size and reduced in exact 2x steps with linear filtering,
// so each output pixel is the box average of 4x4 (or 2x2) samples, on any SDL renderer.
//
// Drawing order (back to front): background, shirt, neck, ears, hair, head, cheeks, eyes
// (white, iris, pupil, skin mask, lids, lashes), brows, nose, mouth (cavity, tongue, lower
// teeth, lower lip, upper teeth, upper lip, lip line).
#include <SDL.h>

#include <filesystem>
#include <functional>
#include <span>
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
  // Both validate() the look first.
  void set_look(const FaceLook& look) {
    validate(look);
    look_ = look;
  }

  // 0 = automatic (4x up to 1024x768 outputs, 2x beyond, limited by the renderer's maximum
  // texture size); 1, 2 or 4 force a factor.
  void set_supersampling(int factor) { forced_factor_ = factor; }
  // The factor the last draw() used.
  int last_supersampling() const { return last_factor_; }

  // Draws the face for `pose` (clamped to the parameter ranges) into the rectangle
  // (0, 0, width, height) of the renderer's current target, covering it completely. The
  // renderer must support render-target textures (all SDL2 renderers here do). Throws
  // sdl::Error when SDL fails. Textures are kept between calls and re-created only when the
  // size or the renderer changes.
  void draw(SDL_Renderer* renderer, const animation::Pose& pose, int width, int height);

  // The face drawn directly (no supersampling) into the current target, scaled by `scale`
  // pixels per face unit with the head centre at (cx, cy). For callers that do their own
  // anti-aliasing; draw() uses it.
  void draw_aliased(SDL_Renderer* renderer, const animation::Pose& pose, double cx, double cy,
                    double scale);

  // Where draw() puts the head centre and how many pixels a face unit is, for a given output.
  struct Placement {
    double cx = 0, cy = 0, scale = 1;
  };
  Placement placement(int width, int height) const;

 private:
  void build(const animation::Pose& pose);
  // primitives, in face units; all append to vertices_/indices_
  void fill_ellipse(FPoint c, double rx, double ry, Rgba colour, int segments = 64);
  void fill_radial(FPoint c, double rx, double ry, Rgba inner, Rgba outer, int segments = 48);
  void fill_convex(std::span<const FPoint> pts, Rgba colour);
  void fill_strip(std::span<const FPoint> a, std::span<const FPoint> b, Rgba colour);
  void fill_ring(std::span<const FPoint> inner, std::span<const FPoint> outer, Rgba colour);
  void stroke(std::span<const FPoint> pts, std::span<const double> half_widths, Rgba colour);
  void add_vertex(FPoint p, Rgba c);
  void flush(SDL_Renderer* renderer, double cx, double cy, double scale);

  void build_head(const animation::Pose& pose);
  void build_eye(const animation::Pose& pose, double side);
  void build_brow(const animation::Pose& pose, double side);
  void build_nose();
  void build_mouth(const animation::Pose& pose);

  FaceLook look_;
  int forced_factor_ = 0;
  int last_factor_ = 0;

  // reused between frames
  std::vector<SDL_Vertex> vertices_;
  std::vector<int> indices_;
  std::vector<FPoint> a_, b_, c_, d_;
  std::vector<double> w_;

  SDL_Renderer* textures_for_ = nullptr;
  int tex_width_ = 0, tex_height_ = 0, tex_factor_ = 0;
  sdl::TexturePtr full_;  // width*factor x height*factor
  sdl::TexturePtr half_;  // width*factor/2 (factor 4 only)
};

// Renders faces without a window: a software renderer drawing into an RGBA surface.
// Needs no SDL video subsystem.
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
