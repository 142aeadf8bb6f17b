#pragma once
#include <SDL.h>

#include "client/display/face_renderer.hpp"
#include "client/display/sdl.hpp"

namespace avspeech::display {

// Draws faces onto one SDL renderer (a window's) through a streaming texture: each frame is
// painted by a FaceRenderer into a frame of our own, uploaded and copied. Made for one
// renderer and owning the texture it made there, so it must go before that renderer does
// (declare it after the renderer's handle); a face for another renderer is another
// RendererFace.
class RendererFace {
 public:
  RendererFace(SDL_Renderer* renderer, FaceLook look);

  // Draws the face for `pose` into the rectangle (0, 0, width, height) of the renderer's
  // current target, covering it completely. The texture is made again only when the size
  // changes. Throws sdl::Error when SDL fails.
  void draw(const animation::Pose& pose, int width, int height);

  FaceRenderer& face() { return face_; }

 private:
  SDL_Renderer* renderer_;
  FaceRenderer face_;
  sdl::SurfacePtr frame_;
  sdl::TexturePtr texture_;
  int texture_width_ = 0, texture_height_ = 0;
};

}  // namespace avspeech::display
