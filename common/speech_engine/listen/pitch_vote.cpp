#include "common/speech_engine/listen/pitch_vote.hpp"

#include <algorithm>

namespace avspeech {

PitchVote::PitchVote(int sample_rate, double voiced_ms)
    : tracker_(shipped_prosody_settings(), sample_rate),
      wanted_(static_cast<std::size_t>(std::max(1.0, voiced_ms / shipped_prosody_settings().hop_ms))) {}

void PitchVote::add(std::span<const std::int16_t> samples) {
  if (decided()) return;
  tracker_.add(samples);
  for (const ProsodyFrame& frame : tracker_.take_before(tracker_.ready_before())) {
    if (frame.f0_hz > 0) voiced_.push_back(frame.f0_hz);
    if (voiced_.size() < wanted_) continue;
    const auto middle = voiced_.begin() + static_cast<std::ptrdiff_t>(voiced_.size() / 2);
    std::nth_element(voiced_.begin(), middle, voiced_.end());
    median_ = *middle;
    decided_at_ = frame.position + tracker_.window() / 2;  // where the frame's window ends
    return;
  }
}

}  // namespace avspeech
