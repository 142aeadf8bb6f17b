// eSpeak NG's timeline against its own audio: the pauses of the timeline must lie over the
// silences of the samples, and the samples' silences over the timeline's pauses. A
// timeline shifted by one audio chunk must fail the same check. Stops against the level of
// the samples: a closure over silence, a release at the burst, also before a pause.
// ctest-labels: speech
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "tests/support/sample_texts.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;

namespace {

struct Span {
  SampleIndex begin, end;
  SampleIndex length() const { return end - begin; }
};

// Runs where the loudest sample within ±2 ms stays below -40 dBFS.
std::vector<Span> silences(const std::vector<std::int16_t>& samples, int rate, SampleIndex min_length) {
  const int half_window = rate / 500;
  const int threshold = 328;
  std::vector<bool> loud(samples.size(), false);
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (std::abs(samples[i]) >= threshold) {
      const std::size_t from = i > static_cast<std::size_t>(half_window) ? i - static_cast<std::size_t>(half_window) : 0;
      const std::size_t to = std::min(samples.size(), i + static_cast<std::size_t>(half_window) + 1);
      std::fill(loud.begin() + static_cast<std::ptrdiff_t>(from), loud.begin() + static_cast<std::ptrdiff_t>(to), true);
    }
  std::vector<Span> out;
  for (std::size_t i = 0; i < samples.size();) {
    if (loud[i]) { ++i; continue; }
    std::size_t j = i;
    while (j < samples.size() && !loud[j]) ++j;
    if (static_cast<SampleIndex>(j - i) >= min_length) out.push_back({static_cast<SampleIndex>(i), static_cast<SampleIndex>(j)});
    i = j;
  }
  return out;
}

// Empty when the timeline's pauses and the audio's silences agree; otherwise one line per
// disagreement.
std::vector<std::string> disagreements(const std::vector<PhonemeSegment>& phonemes,
                                       const std::vector<std::int16_t>& samples, int rate, SampleIndex shift) {
  const SampleIndex min_length = ms_to_samples(60, rate);
  const SampleIndex late = ms_to_samples(15, rate), early = ms_to_samples(40, rate), tail = ms_to_samples(5, rate);
  const auto quiet = silences(samples, rate, ms_to_samples(20, rate));
  std::vector<Span> pauses;
  for (const auto& p : phonemes)
    if (p.is_pause() && p.duration >= min_length) pauses.push_back({p.start + shift, p.end() + shift});

  std::vector<std::string> problems;
  const auto ms = [&](SampleIndex s) { return std::to_string(static_cast<int>(samples_to_ms(s, rate))); };
  for (const Span& pause : pauses) {
    auto it = std::find_if(quiet.begin(), quiet.end(), [&](const Span& q) { return q.begin < pause.end && q.end > pause.begin; });
    if (it == quiet.end()) {
      problems.push_back("pause at " + ms(pause.begin) + " ms has sound under it");
      continue;
    }
    if (it->begin > pause.begin + late) problems.push_back("pause at " + ms(pause.begin) + " ms: silence starts " + ms(it->begin - pause.begin) + " ms late");
    if (it->begin < pause.begin - early) problems.push_back("pause at " + ms(pause.begin) + " ms: silence starts " + ms(pause.begin - it->begin) + " ms early");
    if (it->end < pause.end - tail) problems.push_back("pause at " + ms(pause.begin) + " ms: sound returns " + ms(pause.end - it->end) + " ms before its end");
  }
  for (const Span& q : quiet) {
    if (q.length() < min_length) continue;
    const bool covered = std::any_of(pauses.begin(), pauses.end(), [&](const Span& p) { return q.begin < p.end && q.end > p.begin; });
    if (!covered) problems.push_back("silence at " + ms(q.begin) + " ms (" + ms(q.length()) + " ms) has no pause");
  }
  return problems;
}

std::string join(const std::vector<std::string>& lines) {
  std::ostringstream s;
  for (const auto& l : lines) s << l << "\n";
  return s.str();
}

}  // namespace

TEST_CASE("pauses in the timeline lie over silence in the audio, and silences over pauses") {
  const test::Rendered r = test::render(test::kParagraph);
  REQUIRE(r.outcome.end == SynthesisOutcome::End::completed);
  REQUIRE(r.timeline_error.empty());
  REQUIRE(r.timeline.words().size() >= 200);
  const auto& phonemes = r.timeline.phonemes();
  const auto long_pauses = std::count_if(phonemes.begin(), phonemes.end(), [&](const PhonemeSegment& p) {
    return p.is_pause() && p.duration >= ms_to_samples(60, r.sample_rate);
  });
  INFO(r.timeline.words().size() << " words, " << phonemes.size() << " phonemes, " << long_pauses
                                 << " pauses of 60 ms or more, " << samples_to_ms(static_cast<SampleIndex>(r.samples.size()), r.sample_rate) << " ms of audio");
  CHECK(long_pauses >= 20);
  const auto problems = disagreements(phonemes, r.samples, r.sample_rate, 0);
  INFO(join(problems));
  CHECK(problems.empty());

  SECTION("a timeline one audio chunk late or early fails the same check") {
    const SampleIndex chunk = ms_to_samples(50, r.sample_rate);  // the engine's 50 ms eSpeak buffer
    CHECK_FALSE(disagreements(phonemes, r.samples, r.sample_rate, chunk).empty());
    CHECK_FALSE(disagreements(phonemes, r.samples, r.sample_rate, -chunk).empty());
  }
}

TEST_CASE("the engine hands over every timeline chunk before the audio it covers") {
  const test::Rendered r = test::render(test::kParagraph);
  REQUIRE(r.outcome.end == SynthesisOutcome::End::completed);
  CHECK(r.timeline_before_audio);
  CHECK(r.timeline_error.empty());
  CHECK(r.chunks.size() > 10);  // streamed, not delivered at the end
  CHECK(r.timeline.covered_end() == static_cast<SampleIndex>(r.samples.size()));
  CHECK(r.timeline.finished());
}

TEST_CASE("a voiceless stop starts where the sound stops: its closure lies over the silence before its release") {
  const test::Rendered r = test::render(test::kParagraph);
  REQUIRE(r.outcome.end == SynthesisOutcome::End::completed);
  CHECK(r.outcome.unaligned == 0);
  const int rate = r.sample_rate;
  const auto peak = [&](SampleIndex from, SampleIndex to) {
    int p = 0;
    for (SampleIndex i = std::max<SampleIndex>(from, 0); i < std::min<SampleIndex>(to, static_cast<SampleIndex>(r.samples.size())); ++i)
      p = std::max(p, std::abs(static_cast<int>(r.samples[static_cast<std::size_t>(i)])));
    return p;
  };
  const int silent = 328;  // -40 dBFS
  const SampleIndex ms1 = ms_to_samples(1, rate), ms3 = ms_to_samples(3, rate), ms5 = ms_to_samples(5, rate);
  int stops = 0;
  std::vector<std::string> problems;
  const auto& ph = r.timeline.phonemes();
  for (std::size_t i = 1; i < ph.size(); ++i) {
    const PhonemeSegment& s = ph[i];
    if (s.ipa != "p" && s.ipa != "t" && s.ipa != "k") continue;
    if (ph[i - 1].is_pause() || s.closure < ms_to_samples(10, rate) || s.closure >= s.duration) continue;
    ++stops;
    const auto at = [&](SampleIndex x) { return std::to_string(static_cast<int>(samples_to_ms(x, rate))) + " ms"; };
    if (peak(s.start + ms1, s.release() - ms1) > silent) problems.push_back(s.ipa + " at " + at(s.start) + ": sound inside its closure");
    if (peak(s.start - ms5, s.start) <= silent) problems.push_back(s.ipa + " at " + at(s.start) + ": already silent before its closure");
    if (peak(s.release(), s.release() + ms3) <= silent) problems.push_back(s.ipa + " at " + at(s.start) + ": no burst at its release");
  }
  INFO(stops << " voiceless stops after a sound\n" << join(problems));
  CHECK(stops >= 40);
  CHECK(problems.empty());
}

TEST_CASE("a stop before a pause is released within its sound, and the pause begins where the sound ends") {
  // "bought bread, matches": the d's voice bar, its burst, then silence; eSpeak NG's events
  // put the whole d in its closure and the pause up to 50 ms after the sound.
  int stops = 0;
  std::vector<std::string> problems;
  for (const char* text : {"bought bread, matches", "He stood, and she said good, then left the road.",
                           "A big dog, a red bag, and the club."}) {
    SpeechRequest request;
    request.text = text;
    request.voice = "en-us";
    const test::Rendered r = test::render(request);
    REQUIRE(r.outcome.end == SynthesisOutcome::End::completed);
    const int rate = r.sample_rate;
    const auto n = static_cast<SampleIndex>(r.samples.size());
    const auto sample = [&](SampleIndex i) { return i >= 0 && i < n ? std::abs(int{r.samples[static_cast<std::size_t>(i)]}) : 0; };
    // The audio's own level: the mean square of the first difference (the burst is a click
    // of high frequencies; the voice bar lies below 400 Hz), in dB.
    const auto level_db = [&](SampleIndex from, SampleIndex to) {
      double sum = 0;
      for (SampleIndex i = std::max<SampleIndex>(from, 1); i < std::min(to, n); ++i) {
        const double d = static_cast<double>(r.samples[static_cast<std::size_t>(i)]) - r.samples[static_cast<std::size_t>(i - 1)];
        sum += d * d;
      }
      return 10 * std::log10(sum / static_cast<double>(std::max<SampleIndex>(1, to - from)) + 1);
    };
    const auto at = [&](SampleIndex x) { return std::string(text) + " at " + std::to_string(static_cast<int>(samples_to_ms(x, rate))) + " ms"; };
    const auto& ph = r.timeline.phonemes();
    for (std::size_t i = 1; i + 1 < ph.size(); ++i) {
      const PhonemeSegment& s = ph[i];
      const PhonemeSegment& pause = ph[i + 1];
      if ((s.ipa != "d" && s.ipa != "b" && s.ipa != "ɡ") || !pause.is_pause() || pause.duration < ms_to_samples(60, rate))
        continue;
      ++stops;
      // Where the sound ends: the last sample above -50 dBFS before the pause's end.
      constexpr int kSounding = 104;
      SampleIndex sound_end = pause.end();
      while (sound_end > s.start && sample(sound_end - 1) <= kSounding) --sound_end;
      INFO(at(s.start) << ": " << s.ipa << " " << samples_to_ms(s.duration, rate) << " ms, closure "
                       << samples_to_ms(s.closure, rate) << " ms; the sound ends at " << samples_to_ms(sound_end, rate)
                       << " ms, the pause begins at " << samples_to_ms(pause.start, rate) << " ms");
      if (std::abs(pause.start - sound_end) > ms_to_samples(10, rate))
        problems.push_back(at(s.start) + ": the pause begins " +
                           std::to_string(static_cast<int>(samples_to_ms(pause.start - sound_end, rate))) +
                           " ms after the sound ends");
      if (s.closure <= 0 || s.release() >= std::min(sound_end, s.end())) {
        problems.push_back(at(s.start) + ": " + s.ipa + " has no release before the sound ends");
        continue;
      }
      // The release is the burst: louder than the voice bar of the closure before it.
      const SampleIndex settle = ms_to_samples(5, rate);  // the closure's start still hears the vowel
      const double closure_db = level_db(s.start + settle, s.release());
      const double release_db = level_db(s.release(), std::min(sound_end, s.release() + ms_to_samples(15, rate)));
      if (release_db < closure_db + 6)
        problems.push_back(at(s.start) + ": the release (" + std::to_string(release_db) + " dB) is no louder than the closure (" +
                           std::to_string(closure_db) + " dB)");
    }
  }
  INFO(stops << " voiced stops before a pause\n" << join(problems));
  CHECK(stops >= 3);
  CHECK(problems.empty());
}
