#pragma once
// The few UTF-8 operations avspeech needs: validation and code-point addressing
// (eSpeak NG reports text positions in code points).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace avspeech::utf8 {

// Byte offset of the first malformed sequence (overlong forms, surrogates and values
// beyond U+10FFFF count as malformed), or nullopt when the whole text is valid.
std::optional<std::size_t> first_invalid_byte(std::string_view text);

// How many bytes at the end of `text` begin a character that is not complete yet (0..3): a
// lead byte and the continuation bytes after it, fewer than it announces. Text that arrives
// in pieces is validated without them; they wait for the rest of their character.
std::size_t incomplete_tail(std::string_view text);

// Splits valid UTF-8 into its code points, each as its own string.
std::vector<std::string_view> code_points(std::string_view text);

std::size_t count_code_points(std::string_view text);

// The code points of valid UTF-8 (a malformed byte comes out as itself).
std::u32string decode(std::string_view text);

// Random access by code point into one text (built once, O(1) per lookup).
class CodePointIndex {
 public:
  explicit CodePointIndex(std::string_view text);
  std::size_t size() const { return offsets_.size() - 1; }
  // The bytes of code points [begin, begin + length), clamped to the text.
  std::string_view substr(std::size_t begin, std::size_t length) const;
  std::string_view code_point(std::size_t i) const { return substr(i, 1); }

 private:
  std::string_view text_;
  std::vector<std::uint32_t> offsets_;  // byte offset of each code point, then the text size
};

}  // namespace avspeech::utf8
