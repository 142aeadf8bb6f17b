#include "common/speech_engine/stream/stream_rules.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "avspeech/v1/data.pb.h"
#include "common/proto_json.hpp"
#include "common/ascii.hpp"

namespace avspeech {
namespace {

StreamRules::Ms milliseconds(double value, const char* name, const std::filesystem::path& file) {
  if (!(value >= 0 && value <= 60'000))
    throw std::runtime_error(file.string() + ": " + name + " must be 0..60000 ms");
  return StreamRules::Ms(static_cast<long long>(value));
}

}  // namespace

StreamRules StreamRules::load(const std::filesystem::path& file) {
  v1::StreamRules message;
  load_json_message(file, message);
  StreamRules rules;
  rules.low_water = milliseconds(message.low_water_ms(), "low_water_ms", file);
  rules.clause_idle = milliseconds(message.clause_idle_ms(), "clause_idle_ms", file);
  rules.clause_hold = milliseconds(message.clause_hold_ms(), "clause_hold_ms", file);
  rules.word_idle = milliseconds(message.word_idle_ms(), "word_idle_ms", file);
  rules.word_hold = milliseconds(message.word_hold_ms(), "word_hold_ms", file);
  rules.flush_idle = milliseconds(message.flush_idle_ms(), "flush_idle_ms", file);
  if (message.max_piece_bytes() < 16) throw std::runtime_error(file.string() + ": max_piece_bytes must be at least 16");
  rules.max_piece_bytes = message.max_piece_bytes();
  if (message.next_cut_bytes() > rules.max_piece_bytes)
    throw std::runtime_error(file.string() + ": next_cut_bytes must be at most max_piece_bytes");
  rules.next_cut_bytes = message.next_cut_bytes();
  if (!(message.speech_bytes_per_s() >= 1 && message.speech_bytes_per_s() <= 1000))
    throw std::runtime_error(file.string() + ": speech_bytes_per_s must be 1..1000");
  rules.speech_bytes_per_s = message.speech_bytes_per_s();
  rules.cover_hold = milliseconds(message.cover_hold_ms(), "cover_hold_ms", file);
  rules.cover_horizon = milliseconds(message.cover_horizon_ms(), "cover_horizon_ms", file);
  if (!(message.text_rate_margin() >= 0 && message.text_rate_margin() < 1))
    throw std::runtime_error(file.string() + ": text_rate_margin must be at least 0 and under 1");
  rules.text_rate_margin = message.text_rate_margin();
  if (message.stopped_intervals() < 1 || message.stopped_intervals() > 100)
    throw std::runtime_error(file.string() + ": stopped_intervals must be 1..100");
  rules.stopped_intervals = static_cast<int>(message.stopped_intervals());
  if (message.phrase_bytes() > rules.max_piece_bytes)
    throw std::runtime_error(file.string() + ": phrase_bytes must be at most max_piece_bytes");
  rules.phrase_bytes = message.phrase_bytes();
  if (message.long_phrase_bytes() > rules.max_piece_bytes)
    throw std::runtime_error(file.string() + ": long_phrase_bytes must be at most max_piece_bytes");
  rules.long_phrase_bytes = message.long_phrase_bytes();
  rules.rate_window = milliseconds(message.rate_window_ms(), "rate_window_ms", file);
  if (!(message.phrase_rate_margin() >= 0 && message.phrase_rate_margin() < 1))
    throw std::runtime_error(file.string() + ": phrase_rate_margin must be at least 0 and under 1");
  rules.phrase_rate_margin = message.phrase_rate_margin();
  for (const std::string& word : message.abbreviations()) rules.abbreviations.push_back(ascii_lowercase(word));
  return rules;
}

}  // namespace avspeech
