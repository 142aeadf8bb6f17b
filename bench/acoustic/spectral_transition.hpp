#pragma once
// Where the spectrum starts to move from one shape to another: the landmark of a boundary
// between two sonorants (a liquid or glide and a vowel), whose level hardly changes while
// the formants glide. The spectral shape (spectral_shape.hpp) over a window is fitted, all
// its coefficients at once, with flat - ramp - flat smoothed as the shape is (least squares
// over every ramp start and end, ramps up to 120 ms): the ramp found is the sound's own. Its
// start is the onset of the formant transition, where the articulators start moving toward
// the next sound; its end, where they arrive.
#include <optional>

#include "bench/acoustic/spectral_shape.hpp"

namespace avspeech::acoustic {

struct SpectralTransition {
  double onset = 0, end = 0;  // seconds: the fitted ramp
  double change_db = 0;       // the RMS difference of the two shapes, dB per band
};

// The best-fitting transition within [from, to] (seconds) of at least `min_db`.
std::optional<SpectralTransition> find_transition(const SpectralShape& shape, double from, double to, double min_db);

}  // namespace avspeech::acoustic
