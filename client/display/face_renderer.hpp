#pragma once
// The parametric face (face_painter.hpp) on SDL surfaces, in a window or offscreen.
#include <SDL.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "client/display/face_painter.hpp"
#include "client/display/sdl.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

// The face painted into SDL surfaces: a FacePainter that takes any surface.
class FaceRenderer : public FacePainter {
 public:
  using FacePainter::FacePainter;

  // Paints the face for `pose` over the whole surface, straight into its pixels when it is
  // SDL_PIXELFORMAT_RGBA32 (the surfaces of sdl::create_rgba_surface), through a frame of
  // our own otherwise. A renderer drawing into the surface must have been flushed.
  // `holds_last_face`: the surface holds the face this renderer last drew into it and
  // nothing else, so only what moved since is painted again (the same pixels, less work).
  void draw_into(SDL_Surface* surface, const animation::Pose& pose, bool holds_last_face = false);

 private:
  sdl::SurfacePtr frame_;  // draw_into() a surface of another format: painted here first
};

// Renders faces without a window: the face painted into an RGBA surface, with a software
// renderer on the same surface for overlays. Needs no SDL video subsystem.
class OffscreenFace {
 public:
  OffscreenFace(int width, int height, FaceLook look);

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
  bool holds_face_only_ = false;  // no overlay drawn over the last frame
};

}  // namespace avspeech::display
