#pragma once
// The samples of an utterance that have been produced (synthesized, or received) and not yet
// released to the sink, with the measurements the aligners make on them: where a silence
// starts, where the level rises, where the spectrum turns toward a sound. Positions count from
// the utterance's (or synthesis call's) first sample.
#include <span>
#include <vector>

#include "common/speech_engine/synthesis/spectral_envelope.hpp"
#include "common/speech_engine/synthesis/synthesized_audio.hpp"

namespace avspeech {

class HeldAudio final : public SynthesizedAudio {
 public:
  explicit HeldAudio(const SpectralEnvelope& envelope) : envelope_(envelope) {}

  void append(std::span<const std::int16_t> samples);
  // The held samples before `end` (at most all of them), to hand on; release() then drops them.
  std::span<const std::int16_t> before(SampleIndex end) const;
  void release(SampleIndex end);

  SampleIndex produced() const { return produced_; }
  SampleIndex released() const { return released_; }

  SampleIndex trailing_silence_start(SampleIndex from, SampleIndex to) const override;
  SampleIndex rise_start(SampleIndex from, SampleIndex to, SampleIndex window, double margin_db) const override;
  SampleIndex loudest(SampleIndex from, SampleIndex to, SampleIndex window) const override;
  SampleIndex approach_start(SampleIndex from, SampleIndex to, SampleIndex target, double margin_db) const override;

 private:
  std::vector<double> levels(SampleIndex from, SampleIndex to, SampleIndex window, SampleIndex step) const;

  const SpectralEnvelope& envelope_;
  std::vector<std::int16_t> held_;  // samples from `released_` on
  SampleIndex released_ = 0;
  SampleIndex produced_ = 0;
};

}  // namespace avspeech
