#include "client/display/face_renderer.hpp"

namespace avspeech::display {

using animation::Pose;

void FaceRenderer::draw_into(SDL_Surface* surface, const Pose& pose, bool holds_last_face) {
  if (surface->w <= 0 || surface->h <= 0) return;
  if (surface->format->format != SDL_PIXELFORMAT_RGBA32) {
    const bool frame_made = frame_ && frame_->w == surface->w && frame_->h == surface->h;
    if (!frame_made) {
      frame_ = sdl::create_rgba_surface(surface->w, surface->h);
      sdl::check(SDL_SetSurfaceBlendMode(frame_.get(), SDL_BLENDMODE_NONE), "SDL_SetSurfaceBlendMode");
    }
    draw_into(frame_.get(), pose, frame_made);  // our frame holds nothing but the face
    sdl::check(SDL_BlitSurface(frame_.get(), nullptr, surface, nullptr), "SDL_BlitSurface");
    return;
  }
  if (SDL_MUSTLOCK(surface)) sdl::check(SDL_LockSurface(surface), "SDL_LockSurface");
  try {
    const Canvas canvas{static_cast<std::uint8_t*>(surface->pixels), surface->pitch, surface->w, surface->h};
    if (holds_last_face) paint_over_last(canvas, pose);
    else paint(canvas, pose);
  } catch (...) {
    if (SDL_MUSTLOCK(surface)) SDL_UnlockSurface(surface);
    throw;
  }
  if (SDL_MUSTLOCK(surface)) SDL_UnlockSurface(surface);
}

// ---------------------------------------------------------------------------------------
// offscreen

OffscreenFace::OffscreenFace(int width, int height, FaceLook look)
    : surface_(sdl::create_rgba_surface(width, height)),
      renderer_(sdl::create_software_renderer(surface_.get())),
      face_(look) {}

void OffscreenFace::render(const Pose& pose) { render(pose, {}); }

void OffscreenFace::render(const Pose& pose, const std::function<void(SDL_Renderer*, int, int)>& overlay) {
  // the face goes straight into the surface, under whatever the renderer draws next
  sdl::check(SDL_RenderFlush(renderer_.get()), "SDL_RenderFlush");
  face_.draw_into(surface_.get(), pose, holds_face_only_);
  holds_face_only_ = !overlay;
  if (overlay) overlay(renderer_.get(), surface_->w, surface_->h);
  SDL_RenderPresent(renderer_.get());
}

std::span<const std::uint8_t> OffscreenFace::pixels() const {
  return {static_cast<const std::uint8_t*>(surface_->pixels),
          static_cast<std::size_t>(surface_->pitch) * static_cast<std::size_t>(surface_->h)};
}

Rgba OffscreenFace::pixel(int x, int y) const {
  const auto* p = static_cast<const std::uint8_t*>(surface_->pixels) +
                  static_cast<std::size_t>(y) * surface_->pitch + static_cast<std::size_t>(x) * 4;
  return {p[0], p[1], p[2], p[3]};
}

void OffscreenFace::save_png(const std::filesystem::path& path) const { sdl::save_png(surface_.get(), path); }

}  // namespace avspeech::display
