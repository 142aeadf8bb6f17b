#pragma once
// The silences between the sounds of an utterance, and which of them lies at a given
// punctuation boundary of its text: what a listener hears as the pause there.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/timeline.hpp"

namespace avspeech::bench {

struct SilentRun {
  SampleIndex start = 0;
  SampleIndex length = 0;
  SampleIndex end() const { return start + length; }
};

// Runs of samples with |sample| <= threshold lasting at least min_length samples.
std::vector<SilentRun> silent_runs(std::span<const std::int16_t> samples, int threshold, SampleIndex min_length);

// A place between two words of the text where punctuation stands.
struct Boundary {
  std::uint32_t next_word_begin = 0;  // code point of the text where the word after it starts
  std::string punctuation;            // the punctuation between the words, e.g. "." or ","
  SampleIndex from = 0, to = 0;       // from the start of the word before to the end of the word after
};

// Every place between two consecutive words of the timeline, with the punctuation there
// (empty between words that none separates).
std::vector<Boundary> word_boundaries(const UtteranceTimeline& timeline, std::string_view text);

// Every boundary of `text` that the timeline's words show: consecutive words with any of
// . , ; : ! ? or a dash between them.
std::vector<Boundary> punctuation_boundaries(const UtteranceTimeline& timeline, std::string_view text);

// The longest silent run that overlaps [from, to): the pause, rather than a stop's closure.
std::optional<SilentRun> pause_in(const std::vector<SilentRun>& runs, SampleIndex from, SampleIndex to);

}  // namespace avspeech::bench
