#include "client/display/key_controls.hpp"

#include <SDL.h>

namespace avspeech::display {

bool KeyControls::poll(Screen& screen, DisplayLatency& latency, Logger& log) {
  bool running = true;
  SDL_Event e;
  while (SDL_PollEvent(&e)) {
    if (e.type == SDL_QUIT) running = false;
    if (e.type != SDL_KEYDOWN) continue;
    switch (e.key.keysym.sym) {
      case SDLK_ESCAPE:
      case SDLK_q: running = false; break;
      case SDLK_f: screen.toggle_fullscreen(); break;
      case SDLK_s: shown_.status = !shown_.status; break;
      case SDLK_c: shown_.captions = !shown_.captions; break;
      case SDLK_l: shown_.lipreading = !shown_.lipreading; break;
      case SDLK_UP:
      case SDLK_DOWN:
        if (calibrate_) latency.step(e.key.keysym.sym == SDLK_UP ? +1 : -1, log);
        break;
      default: break;
    }
  }
  return running;
}

}  // namespace avspeech::display
