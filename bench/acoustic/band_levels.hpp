#pragma once
// The level of a recording, in dB, every millisecond, overall and in frequency bands (an
// FFT over a 10 ms Hann window), and reading the 16-bit mono WAV files `avspeech render`
// writes. The measurement side of the acoustic check: it knows nothing of eSpeak NG.
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace avspeech::acoustic {

struct Recording {
  int sample_rate = 0;
  std::vector<std::int16_t> samples;
  double seconds() const { return sample_rate > 0 ? static_cast<double>(samples.size()) / sample_rate : 0; }
};

// Throws std::runtime_error unless the file is PCM, 16 bits, one channel.
Recording read_wav(const std::filesystem::path& path);

// Bands after Liu's landmark detector (JASA 100, 1996), up to 8 kHz.
enum class Band : std::uint8_t {
  all,   // 0 .. Nyquist
  low,   // 0 .. 400 Hz: voicing
  mid,   // 800 .. 3500 Hz: the formants of vowels and sonorants
  high,  // 3500 .. 8000 Hz: frication and bursts
  // Not a band: high - all, the share of the level above 3.5 kHz, which rises where
  // frication takes over from a voice even when the high band itself does not (a vowel's
  // upper harmonics can be louder there than a weak fricative: de "ɪç"). In digital silence
  // the share means nothing: a silent frame (all under 20 dB, or a window reaching into
  // such silence) keeps the last sounding one's,
  // so that frication after a gap (eSpeak NG puts 12 ms of silence before many fricatives)
  // shows where it starts.
  high_share,
};
inline constexpr std::size_t kBandCount = 5;

class BandLevels {
 public:
  static constexpr double kHopSeconds = 0.001;
  static constexpr double kWindowSeconds = 0.010;
  explicit BandLevels(const Recording& recording);

  std::size_t frames() const { return levels_.size(); }
  // dB (of the mean square, 0 dB = one unit of the 16-bit scale) of frame k, centred at k ms.
  double level(Band b, std::size_t k) const { return levels_[k][static_cast<std::size_t>(b)]; }
  double at(Band b, double seconds) const;
  // The level of frame k as the mean power over one glottal period centred on it, where the
  // sound is periodic (glottal_period.hpp; elsewhere the same as level()): what a level
  // landmark between two voiced sounds is found on, so that the ripple of single pulses
  // does not read as a change of level.
  double synchronous(Band b, std::size_t k) const { return synchronous_[k][static_cast<std::size_t>(b)]; }
  // Seconds; 0 where the sound is not periodic.
  double glottal_period(std::size_t k) const;

 private:
  std::vector<std::array<double, kBandCount>> levels_, synchronous_;
  std::vector<double> periods_;
};

}  // namespace avspeech::acoustic
