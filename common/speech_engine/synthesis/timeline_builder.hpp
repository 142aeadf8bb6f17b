#pragma once
// Turns eSpeak NG's event stream into final timeline chunks. A phoneme's duration is known
// only when the next one starts, so the builder tells its caller how far the timeline is
// final ("released"): audio up to that sample may go to the sink, the rest waits.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/timeline.hpp"
#include "common/utf8.hpp"
#include "common/viseme_mapping.hpp"
#include "common/speech_engine/synthesis/espeak_library.hpp"
#include "common/speech_engine/synthesis/synthesized_audio.hpp"

namespace avspeech {

class TimelineBuilder {
 public:
  // `language` selects language-specific mappings; `sample_rate` converts the mapping's
  // boundary rules (durations) to samples. `first_phoneme`: the index of this text's first
  // phoneme in the utterance (a streamed utterance is built piece by piece), which the
  // viseme spans refer to.
  TimelineBuilder(const VisemeMapping& mapping, std::string language, std::string_view text, bool ssml,
                  int sample_rate, std::uint32_t first_phoneme = 0);

  // Feeds events (PhonemeAligner's refined ones: a phoneme's `closure` is kept) up to
  // `audio_end`, the sample before which no later event can lie. Returns the chunk that
  // became final (possibly empty, with begin == end).
  // With `audio`, a pause begins where the sound before it actually stops: eSpeak NG
  // lets a final consonant's event run on over up to ~50 ms of digital silence.
  // Nothing at or after `release_limit` is released yet (the prosody track's frames there
  // are not measured).
  TimelineChunk add(std::span<const EngineEvent> events, SampleIndex audio_end,
                    const SynthesizedAudio* audio = nullptr,
                    SampleIndex release_limit = std::numeric_limits<SampleIndex>::max());

  // Ends the open phoneme at `at` and opens the same phoneme again there, so that the
  // timeline before `at` can be released before the next phoneme starts: audio from elsewhere
  // must not wait for it (a long pause, a phoneme whose end the look-ahead cannot see yet).
  // Nothing changes when no phoneme is open or `at` is not after its start; an open word
  // still holds the release back to its start.
  void split_open_phoneme(SampleIndex at);

  // Closes everything at `audio_end` and returns the final chunk.
  TimelineChunk finish(SampleIndex audio_end);

  // Phoneme symbols that the mapping could not map, in order of first appearance.
  const std::vector<std::string>& unmapped() const { return unmapped_; }
  // The utterance's phonemes so far, `first_phoneme` included.
  std::uint32_t phoneme_count() const { return phoneme_count_; }

 private:
  struct OpenPhoneme { std::string ipa; SampleIndex start; SampleIndex closure; MappedPhoneme mapped; };
  struct OpenWord { std::uint32_t text_begin, text_length; SampleIndex start; bool has_phoneme; };

  void on_phoneme(EngineEvent e, const SynthesizedAudio* audio);
  void on_word(const EngineEvent& e);
  void take_skipped_words(OpenWord& open, std::uint32_t next_begin) const;
  void close_phoneme(SampleIndex end, Viseme next);
  void close_word(SampleIndex end);
  bool is_question(std::uint32_t text_begin) const;
  TimelineChunk take(SampleIndex end, bool final);

  const VisemeMapping& mapping_;
  std::string language_;
  utf8::CodePointIndex text_index_;
  bool ssml_;
  SampleIndex min_pause_silence_;  // pause_min_silence_ms at the engine's rate
  SampleIndex min_pause_sound_;    // pause_min_sound_ms at the engine's rate

  std::optional<OpenPhoneme> open_phoneme_;
  std::optional<OpenWord> open_word_;
  SampleIndex last_sample_ = 0;   // events never move backwards
  SampleIndex released_ = 0;      // the timeline is final before this sample
  std::uint32_t phoneme_count_ = 0;
  TimelineChunk pending_;         // closed items not yet released
  std::vector<std::string> unmapped_;
};

}  // namespace avspeech
