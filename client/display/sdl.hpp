#pragma once
// Small RAII wrappers for the parts of the SDL2 C API the display uses: the library context
// (SDL_Init/SDL_Quit), windows, renderers, textures, surfaces, PNG saving (SDL2_image) and
// fonts (SDL2_ttf). Every failure throws avspeech::sdl::Error with SDL_GetError()'s text.
// No globals: whoever needs SDL owns a Context for as long as SDL is used.
#include <SDL.h>
#include <SDL_ttf.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

namespace avspeech::sdl {

class Error : public std::runtime_error {
 public:
  // "<what>: <SDL_GetError()>"
  explicit Error(const std::string& what);
};

// SDL_Init(flags) .. SDL_Quit(). Contexts may nest (SDL counts its subsystems): each one
// quits exactly the subsystems it initialised.
class Context {
 public:
  explicit Context(Uint32 flags);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // Before constructing a video context on a machine without a screen: select SDL's
  // "offscreen" video driver (falls back to "dummy" when offscreen is not compiled in) unless
  // SDL_VIDEODRIVER is already set in the environment.
  static void prefer_headless_video();

 private:
  Uint32 flags_;
};

// TTF_Init .. TTF_Quit (reference counted by SDL2_ttf as well).
class TtfContext {
 public:
  TtfContext();
  ~TtfContext();
  TtfContext(const TtfContext&) = delete;
  TtfContext& operator=(const TtfContext&) = delete;
};

struct Deleter {
  void operator()(SDL_Window* p) const { SDL_DestroyWindow(p); }
  void operator()(SDL_Renderer* p) const { SDL_DestroyRenderer(p); }
  void operator()(SDL_Texture* p) const { SDL_DestroyTexture(p); }
  void operator()(SDL_Surface* p) const { SDL_FreeSurface(p); }
  void operator()(TTF_Font* p) const { TTF_CloseFont(p); }
};

using WindowPtr = std::unique_ptr<SDL_Window, Deleter>;
using RendererPtr = std::unique_ptr<SDL_Renderer, Deleter>;
using TexturePtr = std::unique_ptr<SDL_Texture, Deleter>;
using SurfacePtr = std::unique_ptr<SDL_Surface, Deleter>;
using FontPtr = std::unique_ptr<TTF_Font, Deleter>;

WindowPtr create_window(const std::string& title, int width, int height, Uint32 flags);
// index -1: the first renderer that supports `flags`.
RendererPtr create_renderer(SDL_Window* window, Uint32 flags, int index = -1);
// A software renderer drawing straight into `surface` (no window, no video subsystem needed).
RendererPtr create_software_renderer(SDL_Surface* surface);
TexturePtr create_texture(SDL_Renderer* renderer, Uint32 format, int access, int width, int height);
// A surface of the given size in SDL_PIXELFORMAT_RGBA32 (bytes R, G, B, A in memory order).
SurfacePtr create_rgba_surface(int width, int height);
FontPtr open_font(const std::filesystem::path& path, int point_size);

// IMG_SavePNG with a clear error naming the file.
void save_png(SDL_Surface* surface, const std::filesystem::path& path);

// Throws Error(what) when `rc` is negative (SDL's convention for failing calls).
inline void check(int rc, const char* what) {
  if (rc < 0) throw Error(what);
}

// Restores the renderer's render target on destruction.
class TargetGuard {
 public:
  explicit TargetGuard(SDL_Renderer* renderer)
      : renderer_(renderer), previous_(SDL_GetRenderTarget(renderer)) {}
  ~TargetGuard() { SDL_SetRenderTarget(renderer_, previous_); }
  TargetGuard(const TargetGuard&) = delete;
  TargetGuard& operator=(const TargetGuard&) = delete;
  SDL_Texture* previous() const { return previous_; }

 private:
  SDL_Renderer* renderer_;
  SDL_Texture* previous_;
};

}  // namespace avspeech::sdl
