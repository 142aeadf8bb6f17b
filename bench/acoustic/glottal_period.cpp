#include "bench/acoustic/glottal_period.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "bench/acoustic/fft.hpp"
#include "bench/acoustic/short_time_spectrum.hpp"

namespace avspeech::acoustic {

GlottalPeriod::GlottalPeriod(const Recording& recording) {
  const int rate = recording.sample_rate;
  if (rate <= 0) return;
  const auto window = static_cast<std::size_t>(std::lround(kWindowSeconds * rate));
  std::size_t n = 1;
  while (n < 2 * window) n <<= 1;  // no circular wrap of the lags searched
  std::vector<double> hann(window);
  for (std::size_t i = 0; i < window; ++i)
    hann[i] = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * (static_cast<double>(i) + 0.5) / static_cast<double>(window));
  // The window's own autocorrelation: dividing by it undoes the taper's fall with the lag.
  std::vector<std::complex<double>> buffer(n);
  std::copy(hann.begin(), hann.end(), buffer.begin());
  fft(buffer);
  for (auto& b : buffer) b = std::norm(b);
  fft(buffer, true);
  std::vector<double> window_correlation(n);
  for (std::size_t i = 0; i < n; ++i) window_correlation[i] = buffer[i].real() / buffer[0].real();
  const auto shortest = static_cast<std::size_t>(std::floor(kShortestSeconds * rate));
  const auto longest = static_cast<std::size_t>(std::ceil(kLongestSeconds * rate));
  const auto total = recording.samples.size();
  std::vector<double> r(longest + 2), coarse;  // one every kHopSeconds
  for_each_spectrum(recording, kWindowSeconds, kHopSeconds, n, [&](const SpectrumFrame& frame) {
    buffer = *frame.bins;
    for (auto& b : buffer) b = std::norm(b);
    fft(buffer, true);
    double period = 0;
    if (buffer[0].real() > 1e-6) {
      for (std::size_t lag = 0; lag < r.size(); ++lag)
        r[lag] = buffer[lag].real() / buffer[0].real() / window_correlation[lag];
      double best = 0;
      for (std::size_t lag = shortest; lag <= longest; ++lag) best = std::max(best, r[lag]);
      // The first local peak nearly as high as the highest: a period, not a multiple of it.
      for (std::size_t lag = shortest; best >= kVoicedCorrelation && lag <= longest; ++lag) {
        if (r[lag] < 0.9 * best || r[lag] < r[lag - 1] || r[lag] < r[lag + 1]) continue;
        const double denominator = r[lag - 1] - 2 * r[lag] + r[lag + 1];
        const double shift = denominator < 0 ? 0.5 * (r[lag - 1] - r[lag + 1]) / denominator : 0;
        period = (static_cast<double>(lag) + std::clamp(shift, -0.5, 0.5)) / rate;
        break;
      }
    }
    coarse.push_back(period);
  });
  // The 40 ms window reaches 20 ms into the sounds on either side: hiss next to a vowel
  // reads the vowel's period. A frame is periodic only where the period just before it and
  // the one just after it are alike (their normalised correlation at least
  // kVoicedCorrelation), so that the frames the level is averaged over are pulses.
  const auto frames_ms = static_cast<std::size_t>(recording.seconds() / BandLevels::kHopSeconds) + 1;
  periods_.assign(frames_ms, 0);
  for (std::size_t k = 0; k < frames_ms && !coarse.empty(); ++k) {
    const auto j = static_cast<std::size_t>(std::llround(static_cast<double>(k) * BandLevels::kHopSeconds / kHopSeconds));
    const double period = coarse[std::min(j, coarse.size() - 1)];
    if (period <= 0) continue;
    const auto lag = static_cast<long long>(std::llround(period * rate));
    const auto centre = static_cast<long long>(std::llround(static_cast<double>(k) * BandLevels::kHopSeconds * rate));
    if (centre - lag < 0 || static_cast<std::size_t>(centre + lag) > total) continue;
    double xy = 0, xx = 0, yy = 0;
    for (long long i = centre - lag; i < centre; ++i) {
      const double x = recording.samples[static_cast<std::size_t>(i)], y = recording.samples[static_cast<std::size_t>(i + lag)];
      xy += x * y;
      xx += x * x;
      yy += y * y;
    }
    if (xx > 0 && yy > 0 && xy / std::sqrt(xx * yy) >= kVoicedCorrelation) periods_[k] = period;
  }
}

double GlottalPeriod::at_frame(std::size_t k) const { return periods_.empty() ? 0 : periods_[std::min(k, periods_.size() - 1)]; }

}  // namespace avspeech::acoustic
