#include "common/speech_engine/listen/mfcc_features.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/speech_engine/synthesis/aubio_objects.hpp"

namespace avspeech {

struct MfccFeatures::Aubio {
  aubio::PhaseVocoder vocoder;
  aubio::Mfcc mfcc;
  aubio::Vector hop;
  aubio::Spectrum spectrum;
  aubio::Vector cepstra;
};

MfccFeatures::MfccFeatures(const MfccSettings& settings) : settings_(settings), aubio_(std::make_unique<Aubio>()) {
  const auto window = static_cast<uint_t>(settings.window), hop = static_cast<uint_t>(settings.hop);
  if (settings.window < 16 || settings.hop < 1 || settings.hop > settings.window || settings.filters < 2 ||
      settings.coefficients < 1 || settings.coefficients > settings.filters || settings.sample_rate <= 0 ||
      !(settings.low_hz >= 0 && settings.low_hz < settings.high_hz && settings.high_hz <= settings.sample_rate / 2.0))
    throw std::invalid_argument("MFCC settings out of range");
  aubio_->vocoder.reset(new_aubio_pvoc(window, hop));
  aubio_->mfcc.reset(new_aubio_mfcc(window, static_cast<uint_t>(settings.filters),
                                    static_cast<uint_t>(settings.coefficients),
                                    static_cast<uint_t>(settings.sample_rate)));
  aubio_->hop.reset(new_fvec(hop));
  aubio_->spectrum.reset(new_cvec(window));
  aubio_->cepstra.reset(new_fvec(static_cast<uint_t>(settings.coefficients)));
  if (!aubio_->vocoder || !aubio_->mfcc || !aubio_->hop || !aubio_->spectrum || !aubio_->cepstra)
    throw std::runtime_error("aubio could not make an MFCC analysis of " + std::to_string(settings.window) + " samples");
  // The HTK mel scale over the span that carries speech's formants and hiss, not aubio's
  // default (Slaney's bands up to half the sample rate, or 0 Hz up).
  if (aubio_mfcc_set_mel_coeffs_htk(aubio_->mfcc.get(), static_cast<smpl_t>(settings.low_hz),
                                    static_cast<smpl_t>(settings.high_hz)) != 0)
    throw std::runtime_error("aubio rejected the MFCC filter bank's span");
}

MfccFeatures::~MfccFeatures() = default;

void MfccFeatures::add(std::span<const std::int16_t> samples) {
  const auto hop = static_cast<std::size_t>(settings_.hop);
  const std::size_t bins = aubio_->spectrum->length;
  // White noise of L dB (mean square, full scale 1) under a Hann window of N samples has an
  // expected squared magnitude of 10^(L/10) * 3N/8 in every bin.
  const double window_power = 3.0 * settings_.window / 8.0;
  for (const std::int16_t s : samples) {
    pending_.push_back(static_cast<float>(s) / 32768.0f);
    if (pending_.size() < hop) continue;
    std::copy(pending_.begin(), pending_.end(), aubio_->hop->data);
    pending_.clear();
    aubio_pvoc_do(aubio_->vocoder.get(), aubio_->hop.get(), aubio_->spectrum.get());
    double raw = 0;
    for (std::size_t b = 0; b < bins; ++b) raw += double{aubio_->spectrum->norm[b]} * aubio_->spectrum->norm[b];
    loudest_db_ = std::max(loudest_db_, 10.0 * std::log10(raw / static_cast<double>(bins) / window_power + 1e-30));
    const double floor_db = std::max(settings_.min_floor_db, loudest_db_ - settings_.floor_below_loudest_db);
    const double floor_power = std::pow(10.0, floor_db / 10.0) * window_power;
    double power = 0;
    for (std::size_t b = 0; b < bins; ++b) {
      const double p = double{aubio_->spectrum->norm[b]} * aubio_->spectrum->norm[b] + floor_power;
      power += p;
      aubio_->spectrum->norm[b] = static_cast<smpl_t>(std::sqrt(p));
    }
    aubio_mfcc_do(aubio_->mfcc.get(), aubio_->spectrum.get(), aubio_->cepstra.get());
    cepstra_.insert(cepstra_.end(), aubio_->cepstra->data, aubio_->cepstra->data + settings_.coefficients);
    levels_.push_back(static_cast<float>(10.0 * std::log10(power / static_cast<double>(bins) / window_power)));
  }
}

std::span<const float> MfccFeatures::cepstra(std::size_t frame) const {
  const auto n = static_cast<std::size_t>(settings_.coefficients);
  return {cepstra_.data() + (frame - first_kept_) * n, n};
}

void MfccFeatures::forget_before(std::size_t frame) {
  const std::size_t drop = std::min(frame, frames()) - std::min(frame, first_kept_);
  if (drop == 0) return;
  const auto n = static_cast<std::ptrdiff_t>(settings_.coefficients);
  cepstra_.erase(cepstra_.begin(), cepstra_.begin() + static_cast<std::ptrdiff_t>(drop) * n);
  levels_.erase(levels_.begin(), levels_.begin() + static_cast<std::ptrdiff_t>(drop));
  first_kept_ += drop;
}

SampleIndex MfccFeatures::centre(std::size_t frame) const {
  return static_cast<SampleIndex>(frame + 1) * settings_.hop - settings_.window / 2;
}

double MfccFeatures::frame_at(SampleIndex sample) const {
  return static_cast<double>(sample + settings_.window / 2) / settings_.hop - 1.0;
}

}  // namespace avspeech
