#include "client/display/renderer_face.hpp"

namespace avspeech::display {

RendererFace::RendererFace(SDL_Renderer* renderer, FaceLook look) : renderer_(renderer), face_(look) {}

void RendererFace::draw(const animation::Pose& pose, int width, int height) {
  if (width <= 0 || height <= 0) return;
  const bool frame_made = frame_ && frame_->w == width && frame_->h == height;
  if (!frame_made) {
    frame_ = sdl::create_rgba_surface(width, height);
    sdl::check(SDL_SetSurfaceBlendMode(frame_.get(), SDL_BLENDMODE_NONE), "SDL_SetSurfaceBlendMode");
  }
  face_.draw_into(frame_.get(), pose, frame_made);  // the frame holds nothing but the face
  if (!texture_ || texture_width_ != width || texture_height_ != height) {
    texture_.reset();  // the renderer is alive (it outlives us), so its texture can go now
    texture_ = sdl::create_texture(renderer_, SDL_PIXELFORMAT_RGBA32, SDL_TEXTUREACCESS_STREAMING, width, height);
    sdl::check(SDL_SetTextureBlendMode(texture_.get(), SDL_BLENDMODE_NONE), "SDL_SetTextureBlendMode");
    texture_width_ = width;
    texture_height_ = height;
  }
  sdl::check(SDL_UpdateTexture(texture_.get(), nullptr, frame_->pixels, frame_->pitch), "SDL_UpdateTexture");
  const SDL_Rect dst{0, 0, width, height};
  sdl::check(SDL_RenderCopy(renderer_, texture_.get(), nullptr, &dst), "SDL_RenderCopy");
}

}  // namespace avspeech::display
