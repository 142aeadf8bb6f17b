#pragma once
// The shipped face's look, for the tests that draw: the drawing has no look of its own, so
// a test draws the face's as the displays do (a test of one coefficient changes that one).
// Header-only, so that only the tests that include it link the painter (tests/CMakeLists.txt).
#include "client/display/face_look.hpp"
#include "tests/support/test_support.hpp"

namespace avspeech::test {

inline const display::FaceLook& shipped_look() {
  static const display::FaceLook look = display::look_of(shipped_face());
  return look;
}

}  // namespace avspeech::test
