#pragma once
// Where streamed text may be cut into pieces that eSpeak NG speaks one call at a time, and
// which cut to take now (the rules of data/speech/streaming.json). Pure functions of the
// text that has arrived, so that every rule is tested alone (tests/test_piece_cutter.cpp).
#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/speech_engine/stream/stream_rules.hpp"

namespace avspeech {

// Byte offsets just after the last boundary of each kind in a text (0: there is none). A
// sentence end is also a clause end, and a clause end also ends a word.
struct Boundaries {
  std::size_t sentence = 0;  // after a sentence's final punctuation (and closing quotes)
  std::size_t clause = 0;    // after a comma, semicolon, colon or dash
  std::size_t word = 0;      // after a whole word: whitespace follows it
  bool end_is_safe = true;   // SSML: the text does not end inside markup or an element
};

// `text` is complete UTF-8 (a character still arriving is not part of it). With `ssml`,
// boundaries count only outside markup and outside elements other than <speak>.
Boundaries find_boundaries(std::string_view text, bool ssml, const std::vector<std::string>& abbreviations);

struct CutSituation {
  bool closed = false;   // no more text will come
  bool started = false;  // a piece of the stream has been spoken already
  // The stream's audio handed over and not yet played: under the rules' low water mark the
  // speech is running low (nothing playing yet counts as running low).
  std::chrono::milliseconds unplayed{0};
  std::chrono::milliseconds idle{0};  // since the last fragment arrived
  std::chrono::milliseconds held{0};  // since the speech began waiting for this text
  std::optional<double> text_bytes_per_s;  // how fast the text has arrived (none: not known yet)
  std::chrono::milliseconds fragment_interval{0};  // the mean time between its fragments so far
  double speech_bytes_per_s = 1;           // how fast the speech says text
};

// The start rule: whether the speech can start (or, having run low, go on) with the
// `text_bytes` of text here and the audio still unplayed, without stalling for the next
// StreamRules::cover_horizon. Over it, text slower than speech (its rate taken
// text_rate_margin lower, for its ups and downs) falls behind by the difference; at its end
// there must still be next_cut_bytes of text to cut, and the low water mark to synthesize
// it. Text whose rate is not known yet (one fragment so far), or that has stopped coming
// (idle for stopped_intervals of its usual interval, and at least clause_idle), is not held:
// waiting would bring nothing.
bool speech_covers_next_cut(std::size_t text_bytes, const CutSituation& situation, const StreamRules& rules);

// The phrase rule: text whose rate is known and, taken phrase_rate_margin lower, no faster
// than the speech's cannot keep the sound going; its silence is put where speech pauses
// anyway, so choose_cut speaks it in whole phrases (sentence or clause ends).
bool speaks_phrases(const CutSituation& situation, const StreamRules& rules);

// Whether a piece of `piece_bytes` ending at a phrase end, spoken at the speech's rate after
// the audio still unplayed, lasts until the next phrase end is expected to arrive: the
// phrase begun after it (`after_bytes` here) needs StreamRules::phrase_bytes in all (at
// least next_cut_bytes more), at the text's rate taken text_rate_margin lower, and the low
// water mark to synthesize it; before the first piece, StreamRules::long_phrase_bytes. Text
// that has stopped coming (idle for word_idle and stopped_intervals of its interval) is not held.
bool speech_covers_next_phrase(std::size_t piece_bytes, std::size_t after_bytes, const CutSituation& situation,
                               const StreamRules& rules);

// How many bytes of `text` to speak now as the next piece; 0 = wait for more.
std::size_t choose_cut(std::string_view text, const CutSituation& situation, const StreamRules& rules, bool ssml);

// Whether a piece holds anything to say: not only whitespace and punctuation.
bool is_speakable(std::string_view piece, bool ssml);

}  // namespace avspeech
