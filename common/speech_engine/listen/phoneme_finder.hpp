#pragma once
// The phonemes of audio this project did not synthesize (another synthesizer, a recording, a
// microphone), found while the sound arrives. A finder is fed the audio in order and hands out
// eSpeak-NG-like events (EngineEvent: phonemes with IPA names, and words and sentences when a
// transcript is known) in the utterance's samples, so that the same TimelineBuilder turns them
// into timeline chunks as it does for eSpeak NG's own events.
//
// A finder says how far its events are final (settled). The audio utterance plays a sample only
// once the timeline covering it is final; when the look-ahead runs out first, it asks the finder
// to give up on the samples before a point (skip_to) and fills them in coarsely itself.
#include <span>
#include <vector>

#include "common/time.hpp"
#include "common/speech_engine/synthesis/espeak_library.hpp"

namespace avspeech {

class PhonemeFinder {
 public:
  virtual ~PhonemeFinder() = default;
  // The next samples of the utterance, at the engine's rate, mono.
  virtual void add(std::span<const std::int16_t> audio) = 0;
  // Appends the events that are final, in order of position, each at or after the last one
  // handed out and before settled(). Phoneme events mark a phoneme's start ("" for silence);
  // the previous phoneme ends there.
  virtual void take(std::vector<EngineEvent>& out) = 0;
  // No event handed out later lies before this sample.
  virtual SampleIndex settled() const = 0;
  // The samples before `until` were given other events: hand out none before it from now on.
  virtual void skip_to(SampleIndex until) = 0;
  // The audio ended after `end` samples: everything becomes final (settled() == end).
  virtual void finish(SampleIndex end) = 0;
};

}  // namespace avspeech
