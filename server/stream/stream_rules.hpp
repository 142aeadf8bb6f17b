#pragma once
// When streamed text is cut into pieces for synthesis: the tunables of
// data/speech/streaming.json (StreamRules in proto/avspeech/v1/data.proto explains each).
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace avspeech {

struct StreamRules {
  using Ms = std::chrono::milliseconds;
  Ms low_water{150};
  Ms clause_idle{250};
  Ms clause_hold{600};
  Ms word_idle{700};
  Ms word_hold{1500};
  Ms flush_idle{1500};
  std::size_t max_piece_bytes = 600;
  std::vector<std::string> abbreviations;  // lower case, without their period

  // Throws std::runtime_error naming the file and what is wrong with it.
  static StreamRules load(const std::filesystem::path& file);
};

}  // namespace avspeech
