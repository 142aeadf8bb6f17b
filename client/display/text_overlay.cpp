#include "client/display/text_overlay.hpp"

#include <algorithm>
#include <cstdio>

namespace avspeech::display {

TextOverlay::TextOverlay(const std::string& font_path) : font_path_(font_path) {
  sdl::open_font(font_path_, 12);  // fail now, not on the first frame
}

void TextOverlay::ensure_fonts(int height) {
  const int size = std::max(10, height / 22);
  if (size == font_height_) return;
  font_height_ = size;
  font_ = sdl::open_font(font_path_, size);
  small_font_ = sdl::open_font(font_path_, std::max(9, size * 2 / 3));
  caption_.clear();
  phoneme_ = {}, status_ = {}, banner_ = {};
}

TextOverlay::Cached& TextOverlay::text_texture(SDL_Renderer* renderer, Cached& slot, const std::string& text,
                                               SDL_Color colour, TTF_Font* font) {
  const int key = colour.r << 16 | colour.g << 8 | colour.b;
  if (slot.texture && slot.text == text && slot.colour == key) return slot;
  slot.text = text;
  slot.colour = key;
  slot.texture.reset();
  slot.w = slot.h = 0;
  if (text.empty()) return slot;
  sdl::SurfacePtr surface(TTF_RenderUTF8_Blended(font, text.c_str(), colour));
  if (!surface) return slot;
  slot.texture.reset(SDL_CreateTextureFromSurface(renderer, surface.get()));
  slot.w = surface->w;
  slot.h = surface->h;
  return slot;
}

void TextOverlay::draw(SDL_Renderer* renderer, int width, int height, const OverlayText& text, bool captions,
                       bool lipreading, bool status) {
  if (renderer != renderer_) {  // textures belong to one renderer
    renderer_ = renderer;
    font_height_ = 0;
  }
  ensure_fonts(height);
  const auto blit = [&](const Cached& c, int x, int y) {
    if (!c.texture) return;
    const SDL_Rect to{x, y, c.w, c.h};
    SDL_RenderCopy(renderer, c.texture.get(), nullptr, &to);
  };
  const auto band = [&](int y, int h) {
    SDL_SetRenderDrawBlendMode(renderer, SDL_BLENDMODE_BLEND);
    SDL_SetRenderDrawColor(renderer, 0, 0, 0, 140);
    const SDL_Rect r{0, y, width, h};
    SDL_RenderFillRect(renderer, &r);
  };
  if (captions && !text.caption.empty()) {
    if (caption_.size() < text.caption.size()) caption_.resize(text.caption.size());
    int total = 0, line = font_height_;
    for (std::size_t i = 0; i < text.caption.size(); ++i) {
      const CaptionRun& run = text.caption[i];
      const SDL_Color colour = run.highlighted ? SDL_Color{255, 214, 10, 255} : SDL_Color{235, 235, 235, 255};
      const auto& c = text_texture(renderer, caption_[i], run.text, colour, font_.get());
      total += c.w;
      line = std::max(line, c.h);
    }
    const int y = height - line * 2 - (status ? line : 0);
    band(y - line / 4, line + line / 2);
    int x = std::max(4, (width - total) / 2);
    for (std::size_t i = 0; i < text.caption.size(); ++i) {
      blit(caption_[i], x, y);
      x += caption_[i].w;
    }
  }
  int top = 0;
  if (!text.banner.empty()) {
    const auto& b = text_texture(renderer, banner_, text.banner, {255, 214, 10, 255}, small_font_.get());
    band(0, b.h + 8);
    blit(b, std::max(4, (width - b.w) / 2), 4);
    top = b.h + 8;
  }
  if (lipreading && !text.viseme.empty()) {
    const auto& p = text_texture(renderer, phoneme_, text.phoneme + "  " + text.viseme, {255, 255, 255, 255}, font_.get());
    band(top, p.h + 8);
    blit(p, 8, top + 4);
  }
  if (status) {
    const auto& s = text_texture(renderer, status_, text.status, {220, 255, 220, 255}, small_font_.get());
    band(height - s.h - 4, s.h + 4);
    blit(s, 6, height - s.h - 2);
  }
}

}  // namespace avspeech::display
