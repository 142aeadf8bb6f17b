// The timeline model: the patent's worked example, chunked appends, rejected chunks.
// ctest-labels: unit
#include <algorithm>
#include <vector>

#include <catch2/catch.hpp>

#include "common/timeline.hpp"
#include "common/timeline_lookup.hpp"

using namespace avspeech;

namespace {

constexpr int kRate = 22050;
SampleIndex ms(double v) { return ms_to_samples(v, kRate); }

// US 5,657,426, FIG. 5: "First, a few practice questions": F 58 ms, RR 109 ms, S 147 ms, T 90 ms.
TimelineChunk patent_example() {
  TimelineChunk c;
  c.begin = 0;
  c.end = ms(404);
  c.final = true;
  const std::pair<const char*, Viseme> units[] = {{"f", Viseme::FF}, {"ɹ", Viseme::RR}, {"s", Viseme::SS}, {"t", Viseme::DD}};
  const double durations[] = {58, 109, 147, 90};
  double start = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    c.phonemes.push_back({units[i].first, ms(start), ms(start + durations[i]) - ms(start)});
    c.visemes.push_back({units[i].second, ms(start), ms(start + durations[i]) - ms(start), static_cast<std::uint32_t>(i)});
    start += durations[i];
  }
  return c;
}

// The example cut at its phoneme boundaries, as the engine sends it.
std::vector<TimelineChunk> split_at_phonemes(const TimelineChunk& whole) {
  std::vector<TimelineChunk> parts;
  SampleIndex begin = 0;
  for (std::size_t i = 0; i < whole.phonemes.size(); ++i) {
    TimelineChunk c;
    c.begin = begin;
    c.end = whole.phonemes[i].end();
    c.final = i + 1 == whole.phonemes.size();
    c.phonemes = {whole.phonemes[i]};
    c.visemes = {whole.visemes[i]};
    parts.push_back(c);
    begin = c.end;
  }
  return parts;
}

}  // namespace

TEST_CASE("the patent's worked example: lookups at the frames it names") {
  UtteranceTimeline t(1, kRate);
  t.append(patent_example());
  CHECK(t.phoneme_at(ms(30))->ipa == "f");
  CHECK(t.viseme_at(ms(30)) == Viseme::FF);
  for (double frame : {62.0, 88.0, 125.0, 147.0}) {
    INFO("frame at " << frame << " ms");
    CHECK(t.viseme_at(ms(frame)) == Viseme::RR);
    CHECK(t.phoneme_at(ms(frame))->ipa == "ɹ");
  }
  CHECK(t.viseme_at(ms(58)) == Viseme::RR);  // F ends at 58 ms: the boundary belongs to RR
  CHECK(t.viseme_at(ms(167)) == Viseme::SS);
  CHECK(t.viseme_at(ms(403.9)) == Viseme::DD);
}

TEST_CASE("before the first phoneme and after the last the face is at rest") {
  UtteranceTimeline t(1, kRate);
  TimelineChunk c = patent_example();
  // Shift everything by 10 ms so that there is time before the first phoneme.
  c.end += ms(10);
  for (auto& p : c.phonemes) p.start += ms(10);
  for (auto& v : c.visemes) v.start += ms(10);
  t.append(c);
  CHECK(t.phoneme_at(0) == nullptr);
  CHECK(t.viseme_at(ms(5)) == Viseme::sil);
  CHECK(t.phoneme_at(ms(414)) == nullptr);
  CHECK(t.viseme_at(ms(414)) == Viseme::sil);
  CHECK(t.viseme_at(ms(5000)) == Viseme::sil);
  CHECK(t.viseme_at(-100) == Viseme::sil);
}

TEST_CASE("chunks appended while synthesis goes on give the same answers as one chunk") {
  const TimelineChunk whole = patent_example();
  UtteranceTimeline one(1, kRate), parts(2, kRate);
  one.append(whole);
  for (const TimelineChunk& c : split_at_phonemes(whole)) {
    parts.append(c);
    CHECK(parts.covered_end() == c.end);
  }
  CHECK(parts.finished());
  for (SampleIndex p = -10; p < whole.end + 10; p += 37) {
    CHECK(one.viseme_at(p) == parts.viseme_at(p));
    CHECK(one.phoneme_index_at(p) == parts.phoneme_index_at(p));
  }
}

TEST_CASE("words, sentences and marks are found by position") {
  UtteranceTimeline t(1, 1000);
  TimelineChunk c;
  c.end = 1000;
  c.final = true;
  c.words = {{"is", 0, 2, 0, 200}, {"it", 3, 2, 300, 200}};
  c.sentences = {{0, 0, true}, {6, 600, false}};
  c.marks = {{"smile", 300}, {"end", 1000}};
  t.append(c);
  CHECK(t.word_at(100)->text == "is");
  CHECK(t.word_at(250) == nullptr);
  CHECK(t.word_at(499)->text == "it");
  CHECK(t.sentence_at(599)->question);
  CHECK_FALSE(t.sentence_at(600)->question);
  CHECK(t.sentence_at(1000) == nullptr);
  CHECK(t.marks().size() == 2);
}

TEST_CASE("chunks that do not continue the timeline are rejected and change nothing") {
  UtteranceTimeline t(1, 1000);
  TimelineChunk first;
  first.end = 100;
  first.phonemes = {{"a", 0, 100}};
  t.append(first);

  TimelineChunk gap;
  gap.begin = 150;
  gap.end = 200;
  CHECK_THROWS_AS(t.append(gap), std::invalid_argument);

  TimelineChunk overlap;
  overlap.begin = 100;
  overlap.end = 200;
  overlap.phonemes = {{"b", 50, 100}};
  CHECK_THROWS_AS(t.append(overlap), std::invalid_argument);

  TimelineChunk outside;
  outside.begin = 100;
  outside.end = 200;
  outside.phonemes = {{"b", 150, 100}};
  CHECK_THROWS_AS(t.append(outside), std::invalid_argument);

  TimelineChunk bad_viseme_ref;
  bad_viseme_ref.begin = 100;
  bad_viseme_ref.end = 200;
  bad_viseme_ref.visemes = {{Viseme::aa, 100, 100, 7}};
  CHECK_THROWS_AS(t.append(bad_viseme_ref), std::invalid_argument);

  CHECK(t.covered_end() == 100);
  CHECK(t.phonemes().size() == 1);

  TimelineChunk last;
  last.begin = 100;
  last.end = 200;
  last.final = true;
  t.append(last);
  TimelineChunk after;
  after.begin = 200;
  after.end = 300;
  CHECK_THROWS_AS(t.append(after), std::invalid_argument);
}

namespace {

// A position that counts the comparisons a lookup makes with it.
struct CountingPosition {
  SampleIndex value;
  int* comparisons;
  friend bool operator<(const CountingPosition& p, SampleIndex start) {
    ++*p.comparisons;
    return p.value < start;
  }
};

}  // namespace

TEST_CASE("lookups stay logarithmic: a long timeline answers correctly in log2(n) comparisons") {
  UtteranceTimeline t(1, 22050);
  TimelineChunk c;
  const int n = 200000;
  c.end = static_cast<SampleIndex>(n) * 100;
  c.final = true;
  for (int i = 0; i < n; ++i) {
    c.phonemes.push_back({"a", i * 100LL, 100});
    c.visemes.push_back({static_cast<Viseme>(i % 15), i * 100LL, 100, static_cast<std::uint32_t>(i)});
  }
  t.append(c);
  std::vector<int> probes;
  for (int i = 0; i < n; i += 997) probes.push_back(i);
  probes.push_back(n - 1);
  for (int i : probes) CHECK(t.viseme_at(i * 100LL + 50) == static_cast<Viseme>(i % 15));

  // The lookup the timeline's *_at use, counted: a bisection makes at most
  // ceil(log2(n + 1)) = 18 comparisons here, a scan up to n.
  int most = 0;
  for (int i : probes) {
    int comparisons = 0;
    const VisemeSegment* s =
        last_starting_by(t.visemes(), &VisemeSegment::start, CountingPosition{i * 100LL + 50, &comparisons});
    REQUIRE(s != nullptr);
    CHECK(s->start == i * 100LL);
    most = std::max(most, comparisons);
  }
  INFO("most comparisons in one lookup: " << most);
  CHECK(most <= 18);
}

TEST_CASE("chunks extended into one, as the server sends a burst, make the same timeline") {
  const TimelineChunk whole = patent_example();
  const std::vector<TimelineChunk> parts = split_at_phonemes(whole);
  TimelineChunk merged = parts.front();
  for (std::size_t i = 1; i < parts.size(); ++i) extend(merged, parts[i]);
  CHECK(merged.begin == 0);
  CHECK(merged.end == whole.end);
  CHECK(merged.final);
  REQUIRE(merged.phonemes.size() == whole.phonemes.size());
  UtteranceTimeline one(1, kRate), from_merged(2, kRate);
  one.append(whole);
  from_merged.append(merged);
  for (SampleIndex p = -10; p < whole.end + 10; p += 37) {
    CHECK(one.viseme_at(p) == from_merged.viseme_at(p));
    CHECK(one.phoneme_index_at(p) == from_merged.phoneme_index_at(p));
  }
}
