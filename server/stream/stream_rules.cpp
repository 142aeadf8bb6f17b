#include "server/stream/stream_rules.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "avspeech/v1/data.pb.h"
#include "common/proto_json.hpp"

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
  for (std::string word : message.abbreviations()) {
    std::transform(word.begin(), word.end(), word.begin(), [](unsigned char c) { return std::tolower(c); });
    rules.abbreviations.push_back(std::move(word));
  }
  return rules;
}

}  // namespace avspeech
