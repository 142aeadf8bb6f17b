#pragma once
// Where streamed text may be cut into pieces that eSpeak NG speaks one call at a time, and
// which cut to take now (the rules of data/speech/streaming.json). Pure functions of the
// text that has arrived, so that every rule is tested alone (tests/test_piece_cutter.cpp).
#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "server/stream/stream_rules.hpp"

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
  bool closed = false;       // no more text will come
  bool running_low = false;  // the stream's audio left to play is under the low water mark
  std::chrono::milliseconds idle{0};  // since the last fragment arrived
  std::chrono::milliseconds held{0};  // since the speech began waiting for this text
};

// How many bytes of `text` to speak now as the next piece; 0 = wait for more.
std::size_t choose_cut(std::string_view text, const CutSituation& situation, const StreamRules& rules, bool ssml);

// Whether a piece holds anything to say: not only whitespace and punctuation.
bool is_speakable(std::string_view piece, bool ssml);

}  // namespace avspeech
