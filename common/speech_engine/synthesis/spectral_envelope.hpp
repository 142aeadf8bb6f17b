#pragma once
// The shape of the spectrum around a point of the synthesized audio, apart from its level:
// what moves when the formants move while the loudness hardly changes (a liquid or glide
// gliding into its vowel). Per window: a Hann-windowed DFT over the bins from 150 to
// 4500 Hz (F1 to F4 of any voice), the log energies of mel-spaced triangular bands, their
// mean taken off. The distance of two shapes is the RMS difference of their band levels in
// dB, so a formant moving by a few hundred Hz changes it by several dB.
//
// The DFT is aubio's FFT (FFTW underneath, any length): the aligner asks for a shape every
// tenth of a window across each liquid, and the direct sums over the bins in use cost more
// CPU than eSpeak NG's synthesis itself (the engine bench: 205 against 50 ms a paragraph).
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace avspeech {

class SpectralEnvelope {
 public:
  using Shape = std::vector<double>;  // one level per band, in dB, mean 0

  // `window`: samples per analysis window (the DFT's length).
  SpectralEnvelope(int sample_rate, std::size_t window);
  ~SpectralEnvelope();
  SpectralEnvelope(const SpectralEnvelope&) = delete;
  SpectralEnvelope& operator=(const SpectralEnvelope&) = delete;

  std::size_t window() const { return window_; }
  // The shape of `samples[begin, begin + window())`; the caller keeps that range inside.
  // (Not for two threads at once: it works in buffers of its own.)
  Shape at(std::span<const std::int16_t> samples, std::size_t begin) const;
  // The power of DFT bin `first_bin() + i` of the last window at() looked at.
  std::size_t first_bin() const { return first_bin_; }
  const std::vector<double>& last_power() const { return power_; }
  static double distance_db(const Shape& a, const Shape& b);

 private:
  struct Band {
    std::size_t first_bin = 0;
    std::vector<double> weights;  // triangular, from first_bin on
  };
  std::size_t window_;
  std::size_t first_bin_ = 0, bins_ = 0;
  std::vector<float> hann_;
  std::vector<Band> bands_;
  struct Fft;
  std::unique_ptr<Fft> fft_;
  mutable std::vector<double> power_;  // [bin - first_bin_]
};

}  // namespace avspeech
