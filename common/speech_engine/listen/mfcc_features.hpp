#pragma once
// Mel-frequency cepstra of audio that arrives piece by piece, frame by frame at a fixed hop:
// aubio's phase vocoder (a Hann-windowed FFT every hop) and its MFCC (a mel filter bank, log,
// DCT). What the transcript aligner compares its reference and the incoming audio by.
//
// The spectrum gets a floor (white noise floor_below_loudest_db below the loudest frame so
// far, and no lower than min_floor_db) before the filter bank: eSpeak NG's pauses are digital
// zeros, whose log energies would otherwise sink to aubio's epsilon and make its silence as
// unlike a recording's quiet room as it is unlike speech; and relative to the loudest, the
// floor hides the same detail of a quiet recording as of a loud one.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/time.hpp"

namespace avspeech {

struct MfccSettings {
  int sample_rate = 0;
  int window = 0;        // samples per analysis window (the FFT's length)
  int hop = 0;           // samples between frames
  int filters = 0;       // mel bands
  int coefficients = 0;  // cepstra kept, c0 (the log level) first
  double low_hz = 0, high_hz = 0;  // the filter bank's span
  double floor_below_loudest_db = 0;  // the spectrum's floor under the loudest frame's level
  double min_floor_db = 0;            // and never below this, dB of full scale
};

class MfccFeatures {
 public:
  explicit MfccFeatures(const MfccSettings& settings);
  ~MfccFeatures();
  MfccFeatures(const MfccFeatures&) = delete;
  MfccFeatures& operator=(const MfccFeatures&) = delete;

  // The next samples; computes every frame whose window they complete.
  void add(std::span<const std::int16_t> samples);

  // Frames computed so far (counting those forgotten).
  std::size_t frames() const { return first_kept_ + levels_.size(); }
  // Frame k's cepstra (settings().coefficients of them); k must not have been forgotten.
  std::span<const float> cepstra(std::size_t frame) const;
  // Frame k's level: dB of full scale, of the windowed samples' mean square (floored).
  float level_db(std::size_t frame) const { return levels_[frame - first_kept_]; }
  // Takes the loudest frame so far to be at least `db` (dB of full scale), before it is heard:
  // the spectrum's floor then hides as much of a recording's leading noise as it will once its
  // speech is heard, rather than showing the noise's every detail until then.
  void assume_loudest(double db) { loudest_db_ = std::max(loudest_db_, db); }
  // Drops the frames before `frame` (a stream's memory stays bounded).
  void forget_before(std::size_t frame);
  std::size_t first_kept() const { return first_kept_; }
  // The sample at the centre of frame k's window. Frame k's window ends at (k + 1) * hop: the
  // first frames' windows reach back before the audio, into zeros.
  SampleIndex centre(std::size_t frame) const;
  // The frame whose centre lies nearest `sample` (possibly past the frames computed so far).
  double frame_at(SampleIndex sample) const;
  const MfccSettings& settings() const { return settings_; }

 private:
  MfccSettings settings_;
  struct Aubio;
  std::unique_ptr<Aubio> aubio_;
  std::vector<float> pending_;   // samples not yet a whole hop
  std::size_t first_kept_ = 0;
  std::vector<float> cepstra_;   // frames from first_kept_ on, x coefficients
  std::vector<float> levels_;
  double loudest_db_ = -1e9;  // of the frames so far, before the floor
};

}  // namespace avspeech
