#pragma once
// Moves eSpeak NG's events to where the sound changes. A PHONEME event is not where its
// phoneme's sound starts: a stop's event is its release (after the closure's silence), a
// vowel after l r w j or a nasal is marked after its onset transition. eSpeak NG's output
// hooks report where the synthesizer starts generating each phoneme (PhonemeStart); the
// aligner pairs those starts with the events and applies one rule per class of sound
// (docs/architecture.md, "Boundaries where the sound changes"):
//   - stops start at their start (the closure), with the release at the event; a voiced
//     stop whose event is its closure (voicing runs on) is released where the level rises
//     into its burst (before a pause, the burst and not the silence after it);
//   - nasals start at their start; a bilabial next to another nasal (one murmur) gets at
//     least bilabial_min_closure of it, from the other nasal, so the lips can shut;
//   - a vowel after a liquid or glide starts where the spectrum starts moving toward it
//     (within the liquid, whose frames eSpeak NG already glides toward the vowel; the liquid
//     keeps liquid_min of its own); after a
//     nasal, whose start coincides with the vowel's, where the level rises out of the murmur
//     (after two nasals, out of the second's: the step between the two is no vowel);
//   - everything else (vowels after stops and fricatives, fricatives, liquids, pauses) stays
//     at its event, which is where its sound starts.
// Words, sentences and SSML marks move with the phoneme that follows them. The result is
// the same event stream, refined, for TimelineBuilder.
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <optional>
#include <vector>

#include "common/viseme_mapping.hpp"
#include "common/speech_engine/synthesis/espeak_library.hpp"
#include "common/speech_engine/synthesis/synthesized_audio.hpp"

namespace avspeech {

class PhonemeAligner {
 public:
  // The mapping's BoundaryRules (data/visemes/espeak-ipa.json), in samples.
  struct Rules {
    SampleIndex rise_window = 0;
    double rise_margin_db = 0;
    SampleIndex bilabial_min_closure = 0;
    double approach_margin_db = 0;
    SampleIndex liquid_min = 0;
  };
  // `is_modifier`: whether a phoneme name is a lone modifier with no sound of its own (ʲ),
  // which the timeline merges into its neighbour.
  explicit PhonemeAligner(Rules rules, std::function<bool(const std::string&)> is_modifier = {})
      : rules_(rules), is_modifier_(std::move(is_modifier)) {}

  // Feeds one chunk (`audio_end`: samples synthesized so far, this chunk's included) and
  // appends to `out` the events whose positions are now final, refined, in order.
  void add(const EngineChunk& chunk, SampleIndex audio_end, const SynthesizedAudio* audio,
           std::vector<EngineEvent>& out);
  // Everything still held, at the end of the call.
  void finish(SampleIndex audio_end, const SynthesizedAudio* audio, std::vector<EngineEvent>& out);

  // No event handed out later lies before this sample: the timeline before it is final.
  SampleIndex settled() const;

  // Repeated starts dropped, and sounding (non-"") events that had no start to pair with
  // (for the tests and the benchmark).
  std::uint64_t repeats_dropped() const { return repeats_; }
  std::uint64_t unpaired_events() const { return unpaired_; }

 private:
  struct Held {
    EngineEvent event;   // sample: the refined start
    int kind = -1;       // eSpeak NG's phoneme type, -1 unpaired
    SampleIndex event_sample = 0;  // where eSpeak NG's event was
    bool drop = false;   // an unnamed non-pause sound eSpeak NG reports as "" (";" glides)
    std::optional<PhonemeStart> mark;  // the start it paired with
    bool modifier = false;  // a lone modifier (is_modifier)
  };

  void take_starts(const EngineChunk& chunk);
  void on_phoneme(const EngineEvent& e, const SynthesizedAudio* audio, std::vector<EngineEvent>& out);
  SampleIndex start_of(const EngineEvent& e, const std::optional<PhonemeStart>& mark, const SynthesizedAudio* audio) const;
  void release(Held& held, SampleIndex next_start, const SynthesizedAudio* audio, std::vector<EngineEvent>& out);
  void emit(Held& held, std::vector<EngineEvent>& out);
  void emit_points(std::vector<EngineEvent>& points, SampleIndex next_start, std::vector<EngineEvent>& out);
  void share_murmur(Held& second, SampleIndex second_end);

  Rules rules_;
  std::function<bool(const std::string&)> is_modifier_;
  std::deque<PhonemeStart> starts_;          // not yet paired, repeats dropped
  std::optional<PhonemeStart> last_start_;   // the last start received, to recognise its repeats
  bool starts_lost_ = false;
  std::optional<Held> phoneme_;              // the last phoneme: its start is known, its release not yet
  int previous_kind_ = -1;                   // the kind of the phoneme before the next one
  bool after_two_nasals_ = false;            // ... and whether that one was a nasal after a nasal
  // The first of two nasals in a row, ended, and the words and marks before the second: held
  // until the second's end is known, so that a bilabial among them can take its minimum.
  std::optional<Held> murmur_;
  std::vector<EngineEvent> murmur_points_;
  std::vector<EngineEvent> points_;          // words, sentences, marks waiting for the phoneme that follows them
  SampleIndex audio_end_ = 0;
  SampleIndex emitted_ = 0;                  // positions handed out never go back
  std::uint64_t repeats_ = 0;
  std::uint64_t unpaired_ = 0;
};

// The aligner for a mapping's BoundaryRules (data/visemes/espeak-ipa.json) and language, at the
// engine's rate: the one the speech engine uses, and the one that renders a transcript.
PhonemeAligner phoneme_aligner_for(const VisemeMapping& mapping, const std::string& language, int sample_rate);

}  // namespace avspeech
