#pragma once
// The shape of the spectrum every millisecond, apart from its level: what moves when the
// formants move. Per frame, an 8 ms Hann FFT, the log energy of 18 mel-spaced triangular
// bands from 150 to 4500 Hz (F1 to F4 of any voice), their mean taken off (the level), and
// the first cepstral coefficients of what is left (a DCT over the bands): the coarse
// envelope, without the ripple of single harmonics. Then the mean of those shapes over
// +-kSmoothing frames, which evens out the glottal pulses (a frame shorter than a pitch
// period sees part of one) and, unlike one long window, weighs a quiet sound's frames as
// much as a loud one's: a long window straddling a liquid and a vowel shows the louder
// sound's shape, which moves an abrupt change toward the quieter side by up to half the
// window. The smoothing is linear, so a fit can undo it exactly (spectral_transition.hpp).
// The DCT is orthonormal: the Euclidean distance between two shapes, divided by
// sqrt(kBands), is the RMS difference of their smoothed band levels in dB; a formant moving
// by a few hundred Hz changes it by several dB even where the band levels' sum hardly
// changes (a liquid or glide into a vowel).
#include <array>
#include <cstddef>
#include <vector>

#include "bench/acoustic/band_levels.hpp"

namespace avspeech::acoustic {

class SpectralShape {
 public:
  static constexpr std::size_t kBands = 18;
  static constexpr std::size_t kCoefficients = 10;  // c1 .. c10
  static constexpr double kLowHz = 150, kHighHz = 4500;
  static constexpr double kWindowSeconds = 0.008;
  static constexpr std::size_t kSmoothing = 8;  // frames either side
  using Vector = std::array<double, kCoefficients>;

  explicit SpectralShape(const Recording& recording);

  std::size_t frames() const { return shapes_.size(); }
  // Frame k, centred at k ms (as BandLevels).
  const Vector& at(std::size_t k) const { return shapes_[k]; }

 private:
  std::vector<Vector> shapes_;
};

}  // namespace avspeech::acoustic
