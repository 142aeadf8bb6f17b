#pragma once
// The pitch of a voice over its first voiced frames: whether it is a man's or a woman's, which
// decides what it is compared with (the transcript aligner's second rendition, the phone
// recognizer's vocal-tract warp). Measured as the prosody track measures eSpeak NG's
// (ProsodyTracker, data/speech/prosody.json: aubio's detector on 40 ms every 10 ms), voiced
// frames only; the median of the first `voiced_ms` of them.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "common/time.hpp"
#include "common/speech_engine/synthesis/prosody_tracker.hpp"

namespace avspeech {

class PitchVote {
 public:
  PitchVote(int sample_rate, double voiced_ms);
  // The voice's next samples (nothing more is measured once decided).
  void add(std::span<const std::int16_t> samples);
  bool decided() const { return decided_at_ >= 0; }
  // The sample where the window of the last frame it took ends.
  SampleIndex decided_at() const { return decided_at_; }
  double median_hz() const { return median_; }

 private:
  ProsodyTracker tracker_;
  std::size_t wanted_;
  std::vector<double> voiced_;
  double median_ = 0;
  SampleIndex decided_at_ = -1;
};

}  // namespace avspeech
