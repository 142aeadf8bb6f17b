#include "common/utf8.hpp"

#include <algorithm>
#include <cstdint>

namespace avspeech::utf8 {
namespace {

// Length of the sequence starting at text[i] if it is well formed, else 0; its code point in
// `decoded` when one is given.
std::size_t sequence_length(std::string_view text, std::size_t i, char32_t* decoded = nullptr) {
  const auto byte = [&](std::size_t k) { return static_cast<std::uint8_t>(text[k]); };
  const std::uint8_t lead = byte(i);
  if (lead < 0x80) {
    if (decoded) *decoded = lead;
    return 1;
  }
  std::size_t length;
  std::uint32_t cp;
  if ((lead & 0xE0) == 0xC0) { length = 2; cp = lead & 0x1F; }
  else if ((lead & 0xF0) == 0xE0) { length = 3; cp = lead & 0x0F; }
  else if ((lead & 0xF8) == 0xF0) { length = 4; cp = lead & 0x07; }
  else return 0;
  if (i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3F);
  }
  static constexpr std::uint32_t kMinimum[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMinimum[length] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  if (decoded) *decoded = cp;
  return length;
}

// Lenient length for text already validated (or for display): never 0.
std::size_t step(std::string_view text, std::size_t i) {
  const std::size_t n = sequence_length(text, i);
  return n == 0 ? 1 : n;
}

}  // namespace

std::optional<std::size_t> first_invalid_byte(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = sequence_length(text, i);
    if (n == 0) return i;
    i += n;
  }
  return std::nullopt;
}

std::size_t incomplete_tail(std::string_view text) {
  const std::size_t n = text.size();
  for (std::size_t back = 1; back <= std::min<std::size_t>(3, n); ++back) {
    const auto byte = static_cast<std::uint8_t>(text[n - back]);
    if ((byte & 0xC0) == 0x80) continue;  // a continuation byte: its lead is further back
    const std::size_t announced = (byte & 0xE0) == 0xC0 ? 2 : (byte & 0xF0) == 0xE0 ? 3 : (byte & 0xF8) == 0xF0 ? 4 : 1;
    return announced > back ? back : 0;
  }
  return 0;
}

std::vector<std::string_view> code_points(std::string_view text) {
  std::vector<std::string_view> out;
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = step(text, i);
    out.push_back(text.substr(i, n));
    i += n;
  }
  return out;
}

std::size_t count_code_points(std::string_view text) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < text.size(); i += step(text, i)) ++count;
  return count;
}

CodePointIndex::CodePointIndex(std::string_view text) : text_(text) {
  offsets_.reserve(text.size() + 1);
  for (std::size_t i = 0; i < text.size(); i += step(text, i)) offsets_.push_back(static_cast<std::uint32_t>(i));
  offsets_.push_back(static_cast<std::uint32_t>(text.size()));
}

std::string_view CodePointIndex::substr(std::size_t begin, std::size_t length) const {
  const std::size_t first = std::min(begin, size());
  const std::size_t last = std::min(first + std::min(length, size()), size());
  return text_.substr(offsets_[first], offsets_[last] - offsets_[first]);
}

std::u32string decode(std::string_view text) {
  std::u32string out;
  for (std::size_t i = 0; i < text.size();) {
    char32_t cp = 0;
    const std::size_t n = sequence_length(text, i, &cp);
    out.push_back(n == 0 ? static_cast<unsigned char>(text[i]) : cp);
    i += n == 0 ? 1 : n;
  }
  return out;
}

}  // namespace avspeech::utf8
