#pragma once
// Read access to the samples of the synthesis call in progress that have not been released
// yet, so that timeline boundaries can follow the sound itself.
#include "common/time.hpp"

namespace avspeech {

class SynthesizedAudio {
 public:
  virtual ~SynthesizedAudio() = default;
  // The first sample of the silence that ends at `to` and starts no earlier than `from`
  // (`to` itself when the sample before `to` is not silent).
  virtual SampleIndex trailing_silence_start(SampleIndex from, SampleIndex to) const = 0;
  // Where the rise of the level into `to` starts: the last point in [from, to] whose level
  // (over `window` samples around it) lies within `margin_db` of the lowest level in
  // [from, to]. `to` when the level never rises more than twice the margin above it.
  virtual SampleIndex rise_start(SampleIndex from, SampleIndex to, SampleIndex window, double margin_db) const = 0;
  // The point in [from, to] where that level is highest (`from` when the span is empty).
  virtual SampleIndex loudest(SampleIndex from, SampleIndex to, SampleIndex window) const = 0;
  // Where the spectrum starts moving toward its shape at `target` (SpectralEnvelope, level
  // apart): the last point in [from, to] whose distance from that shape lies within
  // `margin_db` of the largest distance in [from, to]. `to` when the distance never falls by
  // more than twice the margin.
  virtual SampleIndex approach_start(SampleIndex from, SampleIndex to, SampleIndex target, double margin_db) const = 0;
};

}  // namespace avspeech
