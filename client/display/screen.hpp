#pragma once
// Where avspeech-display's frames go: a window (full screen or not), or, headless, an
// offscreen surface drawn by the software renderer.
#include <functional>
#include <memory>
#include <string>

#include <SDL.h>

#include "client/display/display_options.hpp"
#include "client/display/face_renderer.hpp"
#include "client/display/renderer_face.hpp"
#include "client/display/sdl.hpp"
#include "common/log.hpp"

namespace avspeech::display {

class Screen {
 public:
  Screen(const DisplayOptions& o, const FaceLook& look, Logger& log);

  bool headless() const { return headless_; }
  // Presenting a frame waits for the screen's refresh: a window whose renderer was asked for
  // vsync (--fps left to follow the screen) and says it has it. The frame pacer checks that
  // it really does.
  bool vsync_paces_frames() const { return vsync_; }

  // Draws the face for `pose`, then `overlay(renderer, width, height)` over it if given, and
  // presents the frame.
  using Overlay = std::function<void(SDL_Renderer*, int, int)>;
  void draw(const animation::Pose& pose, const Overlay& overlay);
  // The frame last drawn, as a PNG (headless only: a window's frame is not kept).
  void save_png(const std::string& path);
  void toggle_fullscreen();
  void set_title(const std::string& title);

 private:
  bool headless_;
  bool vsync_ = false;
  std::unique_ptr<sdl::Context> video_;
  sdl::WindowPtr window_;
  sdl::RendererPtr renderer_;
  std::unique_ptr<RendererFace> face_;  // goes before its renderer
  std::unique_ptr<OffscreenFace> offscreen_;
};

}  // namespace avspeech::display
