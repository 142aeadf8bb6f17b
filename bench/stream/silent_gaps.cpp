#include "bench/stream/silent_gaps.hpp"

#include <cstdlib>

#include "common/utf8.hpp"

namespace avspeech::bench {
namespace {

bool is_pause_punctuation(std::string_view cp) {
  static constexpr std::string_view kMarks[] = {".", ",", ";", ":", "!", "?", "\u2014", "\u2013", "\u2026"};
  for (std::string_view m : kMarks)
    if (cp == m) return true;
  return false;
}

}  // namespace

std::vector<SilentRun> silent_runs(std::span<const std::int16_t> samples, int threshold, SampleIndex min_length) {
  std::vector<SilentRun> runs;
  SampleIndex start = -1;
  const auto n = static_cast<SampleIndex>(samples.size());
  for (SampleIndex i = 0; i <= n; ++i) {
    const bool silent = i < n && std::abs(samples[static_cast<std::size_t>(i)]) <= threshold;
    if (silent && start < 0) start = i;
    if (!silent && start >= 0) {
      if (i - start >= min_length) runs.push_back({start, i - start});
      start = -1;
    }
  }
  return runs;
}

std::vector<Boundary> word_boundaries(const UtteranceTimeline& timeline, std::string_view text) {
  const utf8::CodePointIndex index(text);
  const auto& words = timeline.words();
  std::vector<Boundary> out;
  for (std::size_t i = 0; i + 1 < words.size(); ++i) {
    const WordSegment& before = words[i];
    const WordSegment& after = words[i + 1];
    const std::uint32_t gap_begin = before.text_begin + before.text_length;
    if (after.text_begin <= gap_begin) continue;
    std::string punctuation;
    for (std::uint32_t cp = gap_begin; cp < after.text_begin; ++cp) {
      const std::string_view c = index.code_point(cp);
      if (is_pause_punctuation(c)) punctuation += c;
    }
    out.push_back({after.text_begin, punctuation, before.start, after.end()});
  }
  return out;
}

std::vector<Boundary> punctuation_boundaries(const UtteranceTimeline& timeline, std::string_view text) {
  std::vector<Boundary> out = word_boundaries(timeline, text);
  std::erase_if(out, [](const Boundary& b) { return b.punctuation.empty(); });
  return out;
}

std::optional<SilentRun> pause_in(const std::vector<SilentRun>& runs, SampleIndex from, SampleIndex to) {
  std::optional<SilentRun> best;
  for (const SilentRun& r : runs)
    if (r.end() > from && r.start < to && (!best || r.length > best->length)) best = r;
  return best;
}

}  // namespace avspeech::bench
