#pragma once
// The texts the benchmark speaks. Fixed, so that every run and every process synthesizes
// exactly the same input.
#include <cstddef>
#include <string>

namespace avspeech::bench {

// One short sentence (the patent's worked example).
const std::string& sentence_text();

// A paragraph of about 230 words of plain prose (no digits or abbreviations).
const std::string& paragraph_text();

// At least `min_words` words, made of varied sentences (statements, questions,
// exclamations, lists) in a fixed pseudo-random order.
std::string long_text(std::size_t min_words);

std::size_t count_words(const std::string& text);

}  // namespace avspeech::bench
