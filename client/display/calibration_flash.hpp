#pragma once
// --calibrate: the frames whose audio position lies within [click, click + flash length) of
// a calibration click (a kCalibrationClickMark mark, see docs/protocol.md, Calibrate) are a
// full-screen white flash. Decided from the same position as the face, so flash and click
// line up exactly when the display latency is right, and a person can judge it by eye.
#include <chrono>

#include <SDL.h>

#include "client/core/frame_composer.hpp"

namespace avspeech::display {

class CalibrationFlash {
 public:
  explicit CalibrationFlash(std::chrono::nanoseconds length) : length_(length) {}

  // Whether `frame` is heard within a flash (it reads the frame's timeline).
  bool lit(const Frame& frame) const;
  // Draws the flash over the whole picture.
  static void draw(SDL_Renderer* renderer, int width, int height);

 private:
  std::chrono::nanoseconds length_;
};

}  // namespace avspeech::display
