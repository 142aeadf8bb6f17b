#include "common/speech_engine/synthesis/marks_after_full_stops.hpp"

namespace avspeech {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// The length of the self-closing <mark .../> element at `at`, or 0.
std::size_t mark_element_at(std::string_view text, std::size_t at) {
  const std::string_view head = "<mark";
  if (text.substr(at, head.size()) != head) return 0;
  const std::size_t after = at + head.size();
  if (after >= text.size() || !(is_space(text[after]) || text[after] == '/')) return 0;
  const std::size_t close = text.find('>', after);
  if (close == std::string_view::npos || text[close - 1] != '/') return 0;
  return close + 1 - at;
}

}  // namespace

std::string marks_before_full_stops(std::string_view ssml) {
  std::string out;
  out.reserve(ssml.size());
  bool in_tag = false;
  std::size_t i = 0;
  while (i < ssml.size()) {
    const char c = ssml[i];
    if (in_tag || c != '.' || (i > 0 && ssml[i - 1] == '.') || (i + 1 < ssml.size() && ssml[i + 1] == '.')) {
      if (c == '<') in_tag = true;
      else if (c == '>') in_tag = false;
      out += c;
      ++i;
      continue;
    }
    // A single full stop: the spaces and marks after it, the marks first.
    std::size_t j = i + 1;
    std::string marks, gap = ".";
    for (;;) {
      std::size_t k = j;
      while (k < ssml.size() && is_space(ssml[k])) ++k;
      const std::size_t mark = mark_element_at(ssml, k);
      if (mark == 0) break;
      gap += ssml.substr(j, k - j);
      marks += ssml.substr(k, mark);
      j = k + mark;
    }
    // Only where a sentence follows: at the end of the text (or of an element) eSpeak NG keeps
    // the mark, and a stop after a tag would be read out as a word.
    std::size_t next = j;
    while (next < ssml.size() && is_space(ssml[next])) ++next;
    if (marks.empty() || next == ssml.size() || ssml[next] == '<') {
      out += '.';
      ++i;
      continue;
    }
    out += marks;
    out += gap;
    i = j;
  }
  return out;
}

}  // namespace avspeech
