#include "client/display/sdl.hpp"

#include <SDL_image.h>

#include <cstdlib>

namespace avspeech::sdl {

Error::Error(const std::string& what) : std::runtime_error(what + ": " + SDL_GetError()) {}

Context::Context(Uint32 flags) : flags_(flags) {
  if (SDL_InitSubSystem(flags) != 0) throw Error("SDL_Init failed");
}

Context::~Context() {
  SDL_QuitSubSystem(flags_);
  if (SDL_WasInit(SDL_INIT_EVERYTHING) == 0) SDL_Quit();
}

void Context::prefer_headless_video() {
  if (std::getenv("SDL_VIDEODRIVER") != nullptr) return;
  bool have_offscreen = false;
  for (int i = 0; i < SDL_GetNumVideoDrivers(); ++i) {
    const char* name = SDL_GetVideoDriver(i);
    if (name != nullptr && std::string(name) == "offscreen") have_offscreen = true;
  }
  SDL_SetHint(SDL_HINT_VIDEODRIVER, have_offscreen ? "offscreen" : "dummy");
}

TtfContext::TtfContext() {
  if (TTF_Init() != 0) throw Error("TTF_Init failed");
}

TtfContext::~TtfContext() { TTF_Quit(); }

WindowPtr create_window(const std::string& title, int width, int height, Uint32 flags) {
  WindowPtr w(SDL_CreateWindow(title.c_str(), SDL_WINDOWPOS_CENTERED, SDL_WINDOWPOS_CENTERED,
                               width, height, flags));
  if (!w) throw Error("SDL_CreateWindow failed");
  return w;
}

RendererPtr create_renderer(SDL_Window* window, Uint32 flags, int index) {
  RendererPtr r(SDL_CreateRenderer(window, index, flags));
  if (!r) throw Error("SDL_CreateRenderer failed");
  return r;
}

RendererPtr create_software_renderer(SDL_Surface* surface) {
  RendererPtr r(SDL_CreateSoftwareRenderer(surface));
  if (!r) throw Error("SDL_CreateSoftwareRenderer failed");
  return r;
}

TexturePtr create_texture(SDL_Renderer* renderer, Uint32 format, int access, int width, int height) {
  TexturePtr t(SDL_CreateTexture(renderer, format, access, width, height));
  if (!t) {
    throw Error("SDL_CreateTexture " + std::to_string(width) + "x" + std::to_string(height) +
                " failed");
  }
  return t;
}

SurfacePtr create_rgba_surface(int width, int height) {
  SurfacePtr s(SDL_CreateRGBSurfaceWithFormat(0, width, height, 32, SDL_PIXELFORMAT_RGBA32));
  if (!s) {
    throw Error("SDL_CreateRGBSurfaceWithFormat " + std::to_string(width) + "x" +
                std::to_string(height) + " failed");
  }
  return s;
}

FontPtr open_font(const std::filesystem::path& path, int point_size) {
  FontPtr f(TTF_OpenFont(path.c_str(), point_size));
  if (!f) throw Error("TTF_OpenFont " + path.string() + " failed");
  return f;
}

void save_png(SDL_Surface* surface, const std::filesystem::path& path) {
  if (IMG_SavePNG(surface, path.c_str()) != 0) throw Error("IMG_SavePNG " + path.string() + " failed");
}

}  // namespace avspeech::sdl
