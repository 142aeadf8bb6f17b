#include "bench/acoustic/spectral_shape.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "bench/acoustic/short_time_spectrum.hpp"

namespace avspeech::acoustic {
namespace {

double mel(double hz) { return 2595 * std::log10(1 + hz / 700); }
double hz_of_mel(double m) { return 700 * (std::pow(10, m / 2595) - 1); }

}  // namespace

SpectralShape::SpectralShape(const Recording& recording) {
  // A 512-point FFT (the window zero-padded: 43 Hz bins) so that the lowest bands, ~100 Hz
  // wide, still span a few bins.
  std::vector<std::vector<double>> weights;  // per band, per bin
  std::vector<Vector> raw;                   // per frame, before the smoothing
  std::array<std::array<double, kBands>, kCoefficients> dct{};
  for (std::size_t c = 0; c < kCoefficients; ++c)
    for (std::size_t j = 0; j < kBands; ++j)
      dct[c][j] = std::sqrt(2.0 / kBands) *
                  std::cos(std::numbers::pi * static_cast<double>(c + 1) * (static_cast<double>(j) + 0.5) / kBands);
  for_each_spectrum(recording, kWindowSeconds, BandLevels::kHopSeconds, 512, [&](const SpectrumFrame& f) {
    const std::size_t half = f.bins->size() / 2;
    if (weights.empty()) {
      const double lo = mel(kLowHz), hi = mel(kHighHz);
      for (std::size_t j = 0; j < kBands; ++j) {
        const double left = hz_of_mel(lo + (hi - lo) * static_cast<double>(j) / (kBands + 1));
        const double centre = hz_of_mel(lo + (hi - lo) * static_cast<double>(j + 1) / (kBands + 1));
        const double right = hz_of_mel(lo + (hi - lo) * static_cast<double>(j + 2) / (kBands + 1));
        auto& w = weights.emplace_back(half + 1, 0.0);
        for (std::size_t i = 0; i <= half; ++i) {
          const double hz = static_cast<double>(i) * f.bin_hz;
          if (hz > left && hz < centre) w[i] = (hz - left) / (centre - left);
          else if (hz >= centre && hz < right) w[i] = (right - hz) / (right - centre);
        }
      }
    }
    std::array<double, kBands> log_energy{};
    double mean = 0;
    for (std::size_t j = 0; j < kBands; ++j) {
      double e = 0;
      for (std::size_t i = 0; i <= half; ++i)
        if (weights[j][i] > 0) e += weights[j][i] * std::norm((*f.bins)[i]);
      // The same dB scale as BandLevels (+1: digital silence is 0 dB, not minus infinity).
      log_energy[j] = 10 * std::log10(2 * e / (static_cast<double>(f.bins->size()) * f.power_gain) + 1.0);
      mean += log_energy[j] / kBands;
    }
    Vector& shape = raw.emplace_back();
    for (std::size_t c = 0; c < kCoefficients; ++c) {
      double sum = 0;
      for (std::size_t j = 0; j < kBands; ++j) sum += dct[c][j] * (log_energy[j] - mean);
      shape[c] = sum;
    }
  });
  // The mean over +-kSmoothing frames; at the recording's ends, over the frames there are
  // (the first and last frames repeated), so that the smoothing is the same everywhere.
  const auto count = static_cast<long long>(raw.size());
  shapes_.resize(raw.size());
  for (long long k = 0; k < count; ++k) {
    Vector sum{};
    for (long long j = k - static_cast<long long>(kSmoothing); j <= k + static_cast<long long>(kSmoothing); ++j) {
      const auto& v = raw[static_cast<std::size_t>(std::clamp<long long>(j, 0, count - 1))];
      for (std::size_t c = 0; c < kCoefficients; ++c) sum[c] += v[c];
    }
    for (std::size_t c = 0; c < kCoefficients; ++c) shapes_[static_cast<std::size_t>(k)][c] = sum[c] / (2 * kSmoothing + 1);
  }
}

}  // namespace avspeech::acoustic
