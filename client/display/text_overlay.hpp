#pragma once
// Words on screen: captions (the current sentence, the current word highlighted), the
// lip-reading overlay (the phoneme and viseme being heard), the status line and a banner
// (calibration mode's instructions and display latency). Text is
// rendered with SDL2_ttf and cached: a texture is made again only when its text changes.
#include <string>
#include <vector>

#include "client/core/overlay_text.hpp"
#include "client/display/sdl.hpp"

namespace avspeech::display {

class TextOverlay {
 public:
  explicit TextOverlay(const std::string& font_path);  // throws sdl::Error if the font does not open

  void draw(SDL_Renderer* renderer, int width, int height, const OverlayText& text, bool captions, bool lipreading,
            bool status);

 private:
  struct Cached {
    std::string text;
    int colour = 0;
    sdl::TexturePtr texture;
    int w = 0, h = 0;
  };
  Cached& text_texture(SDL_Renderer* renderer, Cached& slot, const std::string& text, SDL_Color colour, TTF_Font* font);
  void ensure_fonts(int height);

  sdl::TtfContext ttf_;
  std::string font_path_;
  int font_height_ = 0;
  sdl::FontPtr font_, small_font_;
  SDL_Renderer* renderer_ = nullptr;  // textures belong to this renderer
  std::vector<Cached> caption_;  // one per run of the caption
  Cached phoneme_, status_, banner_;
};

}  // namespace avspeech::display
