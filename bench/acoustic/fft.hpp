#pragma once
// An in-place iterative radix-2 FFT (size a power of two); `inverse` also divides by n.
#include <complex>
#include <vector>

namespace avspeech::acoustic {

void fft(std::vector<std::complex<double>>& a, bool inverse = false);

}  // namespace avspeech::acoustic
