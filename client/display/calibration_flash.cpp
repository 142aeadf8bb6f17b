#include "client/display/calibration_flash.hpp"

#include <algorithm>

#include "common/calibration_mark.hpp"

namespace avspeech::display {

bool CalibrationFlash::lit(const Frame& frame) const {
  if (!frame.timeline || frame.state != PlaybackState::playing) return false;
  const auto& marks = frame.timeline->marks();
  const SampleIndex flash = duration_to_samples(length_, frame.timeline->sample_rate());
  // The marks at or before the position, newest first; older ones are further away.
  auto it = std::upper_bound(marks.begin(), marks.end(), frame.position,
                             [](SampleIndex p, const Mark& m) { return p < m.position; });
  while (it != marks.begin()) {
    --it;
    if (frame.position - it->position >= flash) return false;
    if (it->name == kCalibrationClickMark) return true;
  }
  return false;
}

void CalibrationFlash::draw(SDL_Renderer* renderer, int width, int height) {
  SDL_SetRenderDrawBlendMode(renderer, SDL_BLENDMODE_NONE);
  SDL_SetRenderDrawColor(renderer, 255, 255, 255, 255);
  const SDL_Rect all{0, 0, width, height};
  SDL_RenderFillRect(renderer, &all);
}

}  // namespace avspeech::display
