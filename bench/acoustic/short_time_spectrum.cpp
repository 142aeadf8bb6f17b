#include "bench/acoustic/short_time_spectrum.hpp"

#include <cmath>
#include <numbers>

#include "bench/acoustic/fft.hpp"

namespace avspeech::acoustic {

void for_each_spectrum(const Recording& recording, double window_seconds, double hop_seconds, std::size_t fft_size,
                       const std::function<void(const SpectrumFrame&)>& each) {
  const int rate = recording.sample_rate;
  const auto window = static_cast<std::size_t>(std::lround(window_seconds * rate));
  std::size_t n = 1;
  while (n < std::max(window, fft_size)) n <<= 1;
  std::vector<double> hann(window);
  double power_gain = 0;
  for (std::size_t i = 0; i < window; ++i) {
    hann[i] = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * (static_cast<double>(i) + 0.5) / static_cast<double>(window));
    power_gain += hann[i] * hann[i];
  }
  const auto total = recording.samples.size();
  const auto frames = static_cast<std::size_t>(recording.seconds() / hop_seconds) + 1;
  std::vector<std::complex<double>> buffer(n);
  SpectrumFrame frame{0, &buffer, static_cast<double>(rate) / static_cast<double>(n), power_gain};
  for (std::size_t k = 0; k < frames; ++k) {
    const auto centre = static_cast<long long>(std::llround(static_cast<double>(k) * hop_seconds * rate));
    std::fill(buffer.begin(), buffer.end(), 0.0);
    for (std::size_t i = 0; i < window; ++i) {
      const long long s = centre - static_cast<long long>(window / 2) + static_cast<long long>(i);
      if (s >= 0 && static_cast<std::size_t>(s) < total) buffer[i] = hann[i] * recording.samples[static_cast<std::size_t>(s)];
    }
    fft(buffer);
    frame.index = k;
    each(frame);
  }
}

}  // namespace avspeech::acoustic
