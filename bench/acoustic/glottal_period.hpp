#pragma once
// The glottal period of a recording every millisecond, where it is voiced: the lag of the
// highest peak of the normalised autocorrelation over a 40 ms window (2.5 to 16 ms: 62 to
// 400 Hz, any eSpeak NG voice) every 5 ms, refined by a parabola through the peak, and
// kept for a frame only where the period before it and the one after it are alike. The level a short
// window reads swings with each glottal pulse; averaged over whole periods it does not
// (band_levels.hpp).
#include <vector>

#include "bench/acoustic/band_levels.hpp"

namespace avspeech::acoustic {

class GlottalPeriod {
 public:
  static constexpr double kWindowSeconds = 0.040;
  static constexpr double kShortestSeconds = 0.0025, kLongestSeconds = 0.016;
  static constexpr double kHopSeconds = 0.005;  // estimated every 5 ms, checked every 1
  static constexpr double kVoicedCorrelation = 0.5;  // below it the frame is not periodic

  explicit GlottalPeriod(const Recording& recording);

  // Seconds, at frame k (k ms); 0 where the sound is not periodic.
  double at_frame(std::size_t k) const;

 private:
  std::vector<double> periods_;  // one every millisecond
};

}  // namespace avspeech::acoustic
