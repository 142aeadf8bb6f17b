#include "common/speech_engine/synthesis/spectral_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/speech_engine/synthesis/aubio_objects.hpp"

namespace avspeech {
namespace {

constexpr double kLowHz = 150, kHighHz = 4500;
constexpr std::size_t kBands = 14;  // about 150 mel apart: one band holds at least two DFT bins at 10 ms

double mel(double hz) { return 2595 * std::log10(1 + hz / 700); }
double hz(double m) { return 700 * (std::pow(10, m / 2595) - 1); }

}  // namespace

struct SpectralEnvelope::Fft {
  aubio::Fft fft;
  aubio::Vector in, spectrum;
  explicit Fft(std::size_t window)
      : fft(new_aubio_fft(static_cast<uint_t>(window))),
        in(new_fvec(static_cast<uint_t>(window))),
        spectrum(new_fvec(static_cast<uint_t>(window))) {
    if (!fft || !in || !spectrum) throw std::invalid_argument("spectral envelope: aubio cannot make an FFT of this window");
  }
};

SpectralEnvelope::SpectralEnvelope(int sample_rate, std::size_t window) : window_(window) {
  if (sample_rate <= 0 || window < 16) throw std::invalid_argument("spectral envelope: bad sample rate or window");
  const double bin_hz = static_cast<double>(sample_rate) / static_cast<double>(window);
  first_bin_ = static_cast<std::size_t>(std::floor(kLowHz / bin_hz));
  const auto last_bin = std::min(static_cast<std::size_t>(std::ceil(kHighHz / bin_hz)), window / 2);
  bins_ = last_bin + 1 - first_bin_;
  hann_.resize(window);
  for (std::size_t n = 0; n < window; ++n)
    hann_[n] = static_cast<float>(0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(n) / static_cast<double>(window)));
  fft_ = std::make_unique<Fft>(window);
  power_.resize(bins_);
  // Triangles on the mel scale: band i rises from edge i to edge i+1 and falls to edge i+2.
  const double low = mel(kLowHz), high = mel(kHighHz);
  for (std::size_t i = 0; i < kBands; ++i) {
    const double left = hz(low + (high - low) * static_cast<double>(i) / (kBands + 1));
    const double centre = hz(low + (high - low) * static_cast<double>(i + 1) / (kBands + 1));
    const double right = hz(low + (high - low) * static_cast<double>(i + 2) / (kBands + 1));
    Band band;
    for (std::size_t b = 0; b < bins_; ++b) {
      const double f = static_cast<double>(first_bin_ + b) * bin_hz;
      const double w = f <= left || f >= right ? 0 : f <= centre ? (f - left) / (centre - left) : (right - f) / (right - centre);
      if (w <= 0) continue;
      if (band.weights.empty()) band.first_bin = b;
      band.weights.resize(b - band.first_bin + 1, 0.0);
      band.weights.back() = w;
    }
    if (band.weights.empty()) throw std::invalid_argument("spectral envelope: a band holds no DFT bin");
    bands_.push_back(std::move(band));
  }
}

SpectralEnvelope::~SpectralEnvelope() = default;

SpectralEnvelope::Shape SpectralEnvelope::at(std::span<const std::int16_t> samples, std::size_t begin) const {
  const std::int16_t* x = samples.data() + begin;
  for (std::size_t n = 0; n < window_; ++n) fft_->in->data[n] = hann_[n] * static_cast<float>(x[n]);
  aubio_fft_do_complex(fft_->fft.get(), fft_->in.get(), fft_->spectrum.get());
  // aubio's layout: the real part of bin k at k, its imaginary part at window - k.
  const float* c = fft_->spectrum->data;
  for (std::size_t b = 0; b < bins_; ++b) {
    const std::size_t k = first_bin_ + b;
    const double re = c[k], im = k == 0 || 2 * k == window_ ? 0.0 : c[window_ - k];
    power_[b] = re * re + im * im;
  }
  const std::vector<double>& power = power_;
  Shape shape(bands_.size());
  double mean = 0;
  for (std::size_t i = 0; i < bands_.size(); ++i) {
    double e = 1.0;  // a floor far below any sound (samples are 16-bit integers)
    for (std::size_t k = 0; k < bands_[i].weights.size(); ++k) e += bands_[i].weights[k] * power[bands_[i].first_bin + k];
    shape[i] = 10 * std::log10(e);
    mean += shape[i];
  }
  mean /= static_cast<double>(shape.size());
  for (double& v : shape) v -= mean;
  return shape;
}

double SpectralEnvelope::distance_db(const Shape& a, const Shape& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return a.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(a.size()));
}

}  // namespace avspeech
