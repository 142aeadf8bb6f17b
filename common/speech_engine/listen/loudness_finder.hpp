#pragma once
// The coarsest lips: from the loudness alone, the jaw rests in silence, opens wide when the
// voice is loud and half-way between. Used where nothing better is known: audio without a
// transcript in a language the recognizer does not know, and the samples the look-ahead could
// not wait for (events_between), so that the sound is never delayed for the lips' sake.
#include <cstdint>
#include <vector>

#include "common/speech_engine/listen/audio_input_settings.hpp"
#include "common/speech_engine/listen/phoneme_finder.hpp"

namespace avspeech {

class LoudnessFinder final : public PhonemeFinder {
 public:
  LoudnessFinder(LoudnessSettings settings, int sample_rate);

  void add(std::span<const std::int16_t> audio) override;
  void take(std::vector<EngineEvent>& out) override;
  SampleIndex settled() const override;
  void skip_to(SampleIndex until) override;
  void finish(SampleIndex end) override;

  // Phoneme events for [from, to) from the frames heard so far, unsmoothed where the smoothing
  // has not decided yet: one at `from`, then one at each change of class.
  std::vector<EngineEvent> events_between(SampleIndex from, SampleIndex to) const;

 private:
  enum Class : std::uint8_t { rest, mid, open };
  static EngineEvent event_for(Class c, SampleIndex at);
  Class classify(double level_db);
  void decide(bool to_the_end);

  const LoudnessSettings settings_;
  const SampleIndex frame_;
  const std::size_t min_run_frames_;
  double peak_db_;
  std::vector<Class> raw_;          // each whole frame's class, as heard
  double partial_sum_ = 0;          // the frame still being filled
  SampleIndex partial_count_ = 0;
  std::vector<EngineEvent> decided_;  // smoothed changes not yet taken
  std::size_t next_frame_ = 0;      // the first frame the smoothing has not decided
  Class current_ = rest;
  bool started_ = false;            // an event at the first position has been decided
  SampleIndex skip_ = 0;
  SampleIndex end_ = -1;            // set by finish()
};

}  // namespace avspeech
