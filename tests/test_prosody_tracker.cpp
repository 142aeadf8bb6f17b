// The timeline's prosody track: the pitch and loudness the server measures on its own audio
// (common/speech_engine/synthesis/prosody_tracker.hpp), checked against tones of known pitch
// and against the samples of real speech, and carried by the timeline and the wire.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "avspeech/v1/timeline.pb.h"
#include "common/speech_engine/synthesis/prosody_tracker.hpp"
#include "common/timeline_proto.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;

namespace {

constexpr int kRate = 22050;

std::vector<std::int16_t> tone(double hz, double amplitude, SampleIndex samples, SampleIndex silence_before = 0) {
  std::vector<std::int16_t> out(static_cast<std::size_t>(silence_before + samples), 0);
  for (SampleIndex i = 0; i < samples; ++i)
    out[static_cast<std::size_t>(silence_before + i)] =
        static_cast<std::int16_t>(std::lround(32767 * amplitude * std::sin(2 * M_PI * hz * static_cast<double>(i) / kRate)));
  return out;
}

std::vector<ProsodyFrame> track(const std::vector<std::int16_t>& audio, std::size_t piece = 1000) {
  ProsodyTracker tracker(shipped_prosody_settings(), kRate);
  for (std::size_t at = 0; at < audio.size(); at += piece)
    tracker.add(std::span(audio).subspan(at, std::min(piece, audio.size() - at)));
  tracker.finish(static_cast<SampleIndex>(audio.size()));
  return tracker.take_before(static_cast<SampleIndex>(audio.size()));
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

TEST_CASE("a tone's pitch and level are measured, every hop, final once the window has passed") {
  const auto audio = tone(150, 0.3, kRate);  // one second
  ProsodyTracker tracker(shipped_prosody_settings(), kRate);
  CHECK(tracker.hop() == 221);  // 10 ms at 22,050 Hz
  tracker.add(std::span(audio).first(5000));
  // Frames are final only where their window (40 ms) has been heard to its end.
  CHECK(tracker.ready_before() <= 5000 - tracker.window() / 2 + tracker.hop());
  CHECK(tracker.ready_before() > 5000 - tracker.window() / 2 - tracker.hop());
  tracker.add(std::span(audio).subspan(5000));
  tracker.finish(static_cast<SampleIndex>(audio.size()));
  const auto frames = tracker.take_before(static_cast<SampleIndex>(audio.size()));
  REQUIRE(frames.size() == static_cast<std::size_t>((kRate + tracker.hop() - 1) / tracker.hop()));
  for (std::size_t k = 0; k < frames.size(); ++k) CHECK(frames[k].position == static_cast<SampleIndex>(k) * tracker.hop());
  // Away from the edges (where the window is half silence) every frame is the tone's.
  const double level = 20 * std::log10(0.3 / std::sqrt(2.0));
  for (std::size_t k = 5; k + 5 < frames.size(); ++k) {
    CHECK(frames[k].f0_hz == Approx(150).margin(1.5));
    CHECK(frames[k].loudness_db == Approx(level).margin(0.2));
  }
}

TEST_CASE("silence has no pitch and the floor's level; a tone starts where its sound does") {
  const SampleIndex onset = 11025;
  const auto frames = track(tone(220, 0.5, 11025, onset));
  const auto& s = shipped_prosody_settings();
  for (const auto& f : frames) {
    if (f.position + 441 <= onset) {  // the whole window silent
      CHECK(f.f0_hz == 0);
      CHECK(f.loudness_db == Approx(s.loudness_floor_db));
    }
  }
  const auto first_voiced = std::find_if(frames.begin(), frames.end(), [](const ProsodyFrame& f) { return f.f0_hz > 0; });
  REQUIRE(first_voiced != frames.end());
  CHECK(std::abs(first_voiced->position - onset) <= 441);  // within half a window of the onset
  CHECK(first_voiced->f0_hz == Approx(220).margin(3));
}

TEST_CASE("a tone ends where its sound does: a frame is voiced while its window holds the tone") {
  // aubio's own silence check looks at the newest hop of the window only: fed hop by hop, it
  // unvoiced the frames up to a hop before a tone's end, whose windows still hold it mostly.
  const SampleIndex length = 11025;
  auto audio = tone(220, 0.5, length);
  audio.resize(static_cast<std::size_t>(2 * length), 0);
  const auto frames = track(audio);
  const auto after_last_voiced = std::find_if(frames.rbegin(), frames.rend(), [](const ProsodyFrame& f) { return f.f0_hz > 0; });
  REQUIRE(after_last_voiced != frames.rend());
  const SampleIndex hop = frames.at(1).position;
  CHECK(after_last_voiced->position >= length - hop);  // voiced to the end's own frame
  CHECK(after_last_voiced->position - length <= 441);   // and no further than half a window past it
  CHECK(after_last_voiced->f0_hz == Approx(220).margin(3));
}

TEST_CASE("a tracker restarted for another utterance measures it as a new one would") {
  const auto first = tone(150, 0.3, 9000), second = tone(260, 0.4, 7000, 3000);
  ProsodyTracker tracker(shipped_prosody_settings(), kRate);
  tracker.add(first);
  tracker.finish(static_cast<SampleIndex>(first.size()));
  CHECK(!tracker.take_before(static_cast<SampleIndex>(first.size())).empty());
  tracker.add(std::span(first).first(4000));  // an utterance cancelled half way
  tracker.restart();
  CHECK(tracker.ready_before() == 0);
  tracker.add(second);
  tracker.finish(static_cast<SampleIndex>(second.size()));
  const auto again = tracker.take_before(static_cast<SampleIndex>(second.size()));
  const auto fresh = track(second);
  REQUIRE(again.size() == fresh.size());
  for (std::size_t k = 0; k < fresh.size(); ++k) {
    CHECK(again[k].position == fresh[k].position);
    CHECK(again[k].f0_hz == fresh[k].f0_hz);
    CHECK(again[k].loudness_db == fresh[k].loudness_db);
  }
}

TEST_CASE("speech's prosody track covers it whole, with the level of its own samples, voiced in its vowels") {
  const test::Rendered r = test::render("Hello there. Can you read my lips? Watch the mouth closely, please.");
  REQUIRE(r.timeline_error.empty());
  const auto& frames = r.timeline.prosody();
  const auto hop = frames.at(1).position - frames.at(0).position;
  REQUIRE(!frames.empty());
  CHECK(frames.front().position == 0);
  CHECK(frames.back().position < r.timeline.covered_end());
  CHECK(frames.back().position + hop >= r.timeline.covered_end());
  for (std::size_t k = 1; k < frames.size(); ++k) CHECK(frames[k].position - frames[k - 1].position == hop);
  // The level is the mean square of the 40 ms about each frame, of the very samples played.
  const SampleIndex half = std::llround(shipped_prosody_settings().window_ms * r.sample_rate / 1000.0) / 2;
  int compared = 0;
  for (std::size_t k = 0; k < frames.size(); k += 7) {
    const SampleIndex from = frames[k].position - half, to = frames[k].position + half;
    double sum = 0;
    for (SampleIndex i = std::max<SampleIndex>(from, 0); i < std::min<SampleIndex>(to, static_cast<SampleIndex>(r.samples.size())); ++i)
      sum += std::pow(r.samples[static_cast<std::size_t>(i)] / 32768.0, 2);
    const double mean = sum / static_cast<double>(to - from);
    if (mean <= 1e-10) continue;
    CHECK(frames[k].loudness_db == Approx(10 * std::log10(mean)).margin(0.11));
    ++compared;
  }
  CHECK(compared > 30);
  // Voiced in the middle of vowels, unvoiced in pauses; pitches a voice has.
  int vowel_frames = 0, voiced_vowel_frames = 0;
  std::vector<double> pitches;
  for (const auto& f : frames) {
    const PhonemeSegment* p = r.timeline.phoneme_at(f.position);
    if (f.f0_hz > 0) pitches.push_back(f.f0_hz);
    if (!p) continue;
    if (p->is_pause() && f.position - p->start > half && p->end() - f.position > half) CHECK(f.f0_hz == 0);
    const VisemeSegment* v = r.timeline.viseme_segment_at(f.position);
    const bool vowel = v && (v->viseme == Viseme::aa || v->viseme == Viseme::E || v->viseme == Viseme::ih ||
                             v->viseme == Viseme::oh);
    if (vowel && f.position - p->start > half && p->end() - f.position > half) {
      ++vowel_frames;
      if (f.f0_hz > 0) ++voiced_vowel_frames;
    }
  }
  CHECK(vowel_frames > 20);
  CHECK(voiced_vowel_frames >= 0.9 * vowel_frames);
  CHECK(median(pitches) > 70);
  CHECK(median(pitches) < 300);
}

TEST_CASE("a higher voice has a higher measured pitch") {
  SpeechRequest low, high;
  low.text = high.text = "The quick brown fox jumps over the lazy dog.";
  low.pitch = 20;
  high.pitch = 80;
  const auto pitches = [](const test::Rendered& r) {
    std::vector<double> hz;
    for (const auto& f : r.timeline.prosody())
      if (f.f0_hz > 0) hz.push_back(f.f0_hz);
    return median(hz);
  };
  const double lower = pitches(test::render(low)), higher = pitches(test::render(high));
  CHECK(higher > lower * 1.15);
}

TEST_CASE("the prosody settings are checked, each key named") {
  const std::string good =
      R"({"hop_ms": 10, "window_ms": 40, "method": "yinfft", "min_f0_hz": 50, "max_f0_hz": 600, "min_confidence": 0.7,
          "silence_db": -50, "loudness_floor_db": -100})";
  CHECK(prosody_settings_from(good, "t").hop_ms == 10);
  const auto refused = [&](std::string from, std::string to) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    try {
      (void)prosody_settings_from(text, "t");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK_THAT(refused("\"hop_ms\": 10,", ""), Catch::Contains("\"hop_ms\": missing"));
  CHECK_THAT(refused("\"hop_ms\": 10", "\"hop_ms\": 10, \"hop\": 3"), Catch::Contains("\"hop\": not a prosody setting"));
  CHECK_THAT(refused("\"window_ms\": 40", "\"window_ms\": 20"), Catch::Contains("two periods"));
  CHECK_THAT(refused("yinfft", "guess"), Catch::Contains("aubio's pitch methods"));
  CHECK_THAT(refused("\"hop_ms\": 10", "\"hop_ms\": 25"), Catch::Contains("two hops"));
  CHECK_THAT(refused("\"min_confidence\": 0.7", "\"min_confidence\": 7"), Catch::Contains("min_confidence"));
}

TEST_CASE("prosody frames are checked by the timeline and carried by the wire in runs") {
  UtteranceTimeline t(1, kRate);
  TimelineChunk c;
  c.begin = 0;
  c.end = 1000;
  c.prosody = {{0, 120, -20}, {221, 0, -60}, {442, 130.5F, -18}};
  t.append(c);
  CHECK(t.prosody().size() == 3);
  TimelineChunk late;
  late.begin = 1000;
  late.end = 2000;
  late.prosody = {{999, 100, -20}};  // before its chunk
  CHECK_THROWS_AS(t.append(late), std::invalid_argument);
  late.prosody = {{1500, std::nanf(""), -20}};
  CHECK_THROWS_AS(t.append(late), std::invalid_argument);
  late.prosody = {{1500, 100, -20}, {1500, 100, -20}};  // two at one position
  CHECK_THROWS_AS(t.append(late), std::invalid_argument);

  // Two spacings (the pieces of a streamed utterance) make two runs; the wire gives them back.
  TimelineChunk both;
  both.begin = 0;
  both.end = 3000;
  both.prosody = {{0, 100, -20}, {221, 101, -21}, {442, 102, -22}, {1000, 90, -30}, {1221, 91, -31}};
  const v1::TimelineChunk m = to_proto(both, 7, kRate);
  REQUIRE(m.prosody_size() == 2);
  CHECK(m.prosody(0).hop() == 221);
  CHECK(m.prosody(1).first() == 1000);
  CHECK(from_proto(m).prosody == both.prosody);
  std::vector<ProsodyFrame> out;
  const float f0[] = {1, 2}, db[] = {-1};
  CHECK_THROWS_AS(append_prosody_run(out, 0, 221, f0, db), std::invalid_argument);
  const float db2[] = {-1, -2};
  CHECK_THROWS_AS(append_prosody_run(out, 0, 0, f0, db2), std::invalid_argument);
  CHECK_THROWS_AS(append_prosody_run(out, std::numeric_limits<SampleIndex>::max() - 5, 221, f0, db2), std::invalid_argument);
}
