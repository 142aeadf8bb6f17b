#pragma once
// When streamed text is cut into pieces for synthesis: the tunables of
// data/speech/streaming.json (StreamRules in proto/avspeech/v1/data.proto explains each).
// The file is their one home: nothing here has a value of its own, so that a rule cannot
// differ between the code and the data (load() fills every field).
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace avspeech {

struct StreamRules {
  using Ms = std::chrono::milliseconds;
  Ms low_water{};
  Ms clause_idle{};
  Ms clause_hold{};
  Ms word_idle{};
  Ms word_hold{};
  Ms flush_idle{};
  std::size_t max_piece_bytes = 0;
  // The start rule: speech begins (and, once it has run low, goes on) only when what is
  // buffered lasts the horizon at the rates seen (speech_covers_next_cut, piece_cutter.hpp).
  std::size_t next_cut_bytes = 0;  // left to cut at the horizon's end; 0: no start rule
  double speech_bytes_per_s = 0;   // how fast the speech says text until a stream has measured it
  Ms cover_hold{};                 // the longest the rule keeps speech waiting
  Ms cover_horizon{};              // how far ahead the rule keeps the speech from stalling
  double text_rate_margin = 0;     // the text's rate is taken this share lower
  int stopped_intervals = 0;       // idle for this many of its usual intervals, the text has stopped
  // Phrases: text no faster than speech is spoken in whole phrases (choose_cut, piece_cutter.hpp).
  std::size_t phrase_bytes = 0;  // the expected length of a phrase; 0: no phrase rule
  std::size_t long_phrase_bytes = 0;  // before the first piece: a long phrase, which the lag must cover
  Ms rate_window{};              // the text's rate over the last this long; 0: its whole history
  double phrase_rate_margin = 0;  // judging it against the speech's, the text's rate is taken this share lower
  std::vector<std::string> abbreviations;  // lower case, without their period

  // Throws std::runtime_error naming the file and what is wrong with it.
  static StreamRules load(const std::filesystem::path& file);
};

}  // namespace avspeech
