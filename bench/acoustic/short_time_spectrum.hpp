#pragma once
// The recording's spectrum every hop: a Hann window centred on each frame (frame k at
// k * hop), zero-padded to a power of two, FFT. The one framing the acoustic check's
// measures (band levels, spectral shape) share.
#include <complex>
#include <cstddef>
#include <functional>
#include <vector>

#include "bench/acoustic/band_levels.hpp"

namespace avspeech::acoustic {

struct SpectrumFrame {
  std::size_t index = 0;                          // frame k
  const std::vector<std::complex<double>>* bins;  // the FFT, size n (one-sided use: 0 .. n/2)
  double bin_hz = 0;
  double power_gain = 0;                          // sum of the window's squares (Parseval)
};

// Calls `each` for frames 0 .. floor(seconds / hop), in order.
void for_each_spectrum(const Recording& recording, double window_seconds, double hop_seconds, std::size_t fft_size,
                       const std::function<void(const SpectrumFrame&)>& each);

}  // namespace avspeech::acoustic
