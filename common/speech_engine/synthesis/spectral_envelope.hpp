#pragma once
// The shape of the spectrum around a point of the synthesized audio, apart from its level:
// what moves when the formants move while the loudness hardly changes (a liquid or glide
// gliding into its vowel). Per window: a Hann-windowed DFT over the bins from 150 to
// 4500 Hz (F1 to F4 of any voice), the log energies of mel-spaced triangular bands, their
// mean taken off. The distance of two shapes is the RMS difference of their band levels in
// dB, so a formant moving by a few hundred Hz changes it by several dB.
#include <cstdint>
#include <span>
#include <vector>

namespace avspeech {

class SpectralEnvelope {
 public:
  using Shape = std::vector<double>;  // one level per band, in dB, mean 0

  // `window`: samples per analysis window (the DFT's length).
  SpectralEnvelope(int sample_rate, std::size_t window);

  std::size_t window() const { return window_; }
  // The shape of `samples[begin, begin + window())`; the caller keeps that range inside.
  Shape at(std::span<const std::int16_t> samples, std::size_t begin) const;
  static double distance_db(const Shape& a, const Shape& b);

 private:
  struct Band {
    std::size_t first_bin = 0;
    std::vector<double> weights;  // triangular, from first_bin on
  };
  std::size_t window_;
  std::size_t first_bin_ = 0, bins_ = 0;
  std::vector<double> hann_;
  std::vector<double> cos_, sin_;  // [bin - first_bin_][n]: the DFT's kernel for the bins in use
  std::vector<Band> bands_;
};

}  // namespace avspeech
