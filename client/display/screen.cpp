#include "client/display/screen.hpp"

namespace avspeech::display {

Screen::Screen(const DisplayOptions& o, const FaceLook& look, Logger& log) : headless_(o.headless) {
  if (headless_) {
    offscreen_ = std::make_unique<OffscreenFace>(o.width, o.height, look);
    log.info("headless: drawing offscreen with the software renderer, " + std::to_string(o.width) + "x" +
             std::to_string(o.height));
    return;
  }
  video_ = std::make_unique<sdl::Context>(SDL_INIT_VIDEO);
  Uint32 flags = SDL_WINDOW_RESIZABLE | SDL_WINDOW_ALLOW_HIGHDPI;
  if (o.fullscreen) flags |= SDL_WINDOW_FULLSCREEN_DESKTOP;
  window_ = sdl::create_window("avspeech", o.width, o.height, flags);
  const bool follow_refresh = o.fps == DisplayOptions::kScreenRefresh;
  renderer_ = sdl::create_renderer(window_.get(), SDL_RENDERER_ACCELERATED | (follow_refresh ? SDL_RENDERER_PRESENTVSYNC : 0));
  SDL_RendererInfo info{};
  vsync_ = follow_refresh && SDL_GetRendererInfo(renderer_.get(), &info) == 0 && (info.flags & SDL_RENDERER_PRESENTVSYNC);
  if (follow_refresh && !vsync_)
    log.warn("the renderer cannot wait for the screen's refresh (no vsync); frames are scheduled at 60 a second");
  face_ = std::make_unique<RendererFace>(renderer_.get(), look);
  if (o.fullscreen) {
    SDL_ShowCursor(SDL_DISABLE);
    SDL_DisableScreenSaver();
  }
}

void Screen::draw(const animation::Pose& pose, const Overlay& overlay) {
  if (headless_) return offscreen_->render(pose, overlay);
  int w = 0, h = 0;
  SDL_GetRendererOutputSize(renderer_.get(), &w, &h);
  face_->draw(pose, w, h);
  if (overlay) overlay(renderer_.get(), w, h);
  SDL_RenderPresent(renderer_.get());
}

void Screen::save_png(const std::string& path) {
  if (headless_) offscreen_->save_png(path);
}

void Screen::toggle_fullscreen() {
  if (!window_) return;
  const bool full = SDL_GetWindowFlags(window_.get()) & SDL_WINDOW_FULLSCREEN_DESKTOP;
  SDL_SetWindowFullscreen(window_.get(), full ? 0 : SDL_WINDOW_FULLSCREEN_DESKTOP);
  SDL_ShowCursor(full ? SDL_ENABLE : SDL_DISABLE);
}

void Screen::set_title(const std::string& title) {
  if (window_) SDL_SetWindowTitle(window_.get(), title.c_str());
}

}  // namespace avspeech::display
