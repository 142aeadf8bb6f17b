// TimelineBuilder on hand-made event streams: what becomes final when, and eSpeak NG's
// quirks (zero-length words, 0 ms phonemes, split pauses, language switches).
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <algorithm>

#include "common/speech_engine/synthesis/timeline_builder.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using Type = EngineEvent::Type;

namespace {
EngineEvent phoneme(const char* ipa, SampleIndex at) { return {Type::phoneme, at, 0, 0, ipa}; }
EngineEvent word(int position, int length, SampleIndex at) { return {Type::word, at, position, length, {}}; }
EngineEvent sentence(int position, SampleIndex at) { return {Type::sentence, at, position, 0, {}}; }
EngineEvent mark(const char* name, SampleIndex at) { return {Type::mark, at, 0, 0, name}; }
}  // namespace

TEST_CASE("a chunk becomes final only up to the first phoneme or word still open") {
  const std::string text = "Hello?";
  TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 22050);
  UtteranceTimeline t(1, 22050);

  std::vector<EngineEvent> first = {sentence(1, 0), phoneme("", 0), word(1, 5, 100), phoneme("h", 120),
                                    phoneme("ə", 300), phoneme("l", 500), phoneme("oʊ", 700)};
  TimelineChunk c1 = b.add(first, 800);
  // The pause [0,120) straddles the open word's start (100): nothing is final yet.
  CHECK(c1.begin == 0);
  CHECK(c1.end == 0);
  t.append(c1);

  std::vector<EngineEvent> second = {phoneme("", 900)};
  TimelineChunk c2 = b.add(second, 1000);
  CHECK(c2.end == 900);  // the pause at 900 is still open
  REQUIRE(c2.phonemes.size() == 5);
  CHECK(c2.phonemes[4].ipa == "oʊ");
  CHECK(c2.phonemes[4].duration == 200);
  REQUIRE(c2.words.size() == 1);
  CHECK(c2.words[0].text == "Hello");
  CHECK(c2.words[0].start == 100);
  CHECK(c2.words[0].end() == 900);  // a word ends where the pause after it begins
  REQUIRE(c2.sentences.size() == 1);
  CHECK(c2.sentences[0].question);
  // oʊ is split 60/40 into oh then ou.
  const auto& v = c2.visemes;
  REQUIRE(v.size() == 6);
  CHECK(v[4].viseme == Viseme::oh);
  CHECK(v[4].duration == 120);
  CHECK(v[5].viseme == Viseme::ou);
  CHECK(v[5].start == 820);
  t.append(c2);

  TimelineChunk last = b.finish(1200);
  CHECK(last.final);
  CHECK(last.begin == 900);
  CHECK(last.end == 1200);
  REQUIRE(last.phonemes.size() == 1);
  CHECK(last.phonemes[0].is_pause());
  t.append(last);
  CHECK(t.finished());
  CHECK(t.viseme_at(850) == Viseme::ou);
  CHECK(t.phoneme_at(50)->is_pause());
}

TEST_CASE("eSpeak NG's quirks are filtered out") {
  const std::string text = "one two";
  TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 22050);
  std::vector<EngineEvent> events = {
      word(1, 3, 0),  phoneme("w", 0),   phoneme("ʌ", 100), phoneme("n", 200),
      phoneme("l", 300),                                       // 0 ms: dropped
      phoneme("", 300), phoneme("", 400),                      // one pause, split in two
      word(1, 0, 450),                                         // stale zero-length word: dropped
      phoneme("(en)", 450),                                    // language switch: dropped
      word(5, 3, 500), phoneme("t", 500), phoneme("uː", 600)};
  UtteranceTimeline t(1, 22050);
  t.append(b.add(events, 700));
  t.append(b.finish(800));
  const TimelineChunk c = t.as_chunk();
  std::vector<std::string> ipa;
  for (const auto& p : c.phonemes) ipa.push_back(p.ipa);
  CHECK(ipa == std::vector<std::string>{"w", "ʌ", "n", "", "t", "uː"});
  CHECK(c.phonemes[3].start == 300);
  CHECK(c.phonemes[3].duration == 200);  // the two pause events make one pause up to "t"
  REQUIRE(c.words.size() == 2);
  CHECK(c.words[0].text == "one");
  CHECK(c.words[0].end() == 300);
  CHECK(c.words[1].text == "two");
  CHECK(b.unmapped().empty());
}

TEST_CASE("marks land at their sample; unknown phonemes are reported") {
  const std::string text = "<speak>a <mark name=\"m\"/> b</speak>";
  TimelineBuilder b(test::shipped_mapping(), "en-us", text, true, 22050);
  std::vector<EngineEvent> events = {phoneme("a", 0), mark("m", 100), phoneme("ʭ", 100), phoneme("b", 200)};
  TimelineChunk c1 = b.add(events, 250);
  CHECK(c1.end == 200);
  REQUIRE(c1.marks.size() == 1);
  CHECK(c1.marks[0].name == "m");
  CHECK(c1.marks[0].position == 100);
  b.finish(300);
  REQUIRE(b.unmapped().size() == 1);
  CHECK(b.unmapped()[0] == "ʭ");
}

TEST_CASE("events that go backwards or past the audio are clamped, never reordered") {
  const std::string text = "x";
  TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 22050);
  UtteranceTimeline t(1, 22050);
  std::vector<EngineEvent> events = {phoneme("a", 100), phoneme("b", 50), phoneme("s", 5000)};
  t.append(b.add(events, 300));
  t.append(b.finish(400));
  CHECK(t.finished());
  for (std::size_t i = 1; i < t.phonemes().size(); ++i) CHECK(t.phonemes()[i].start >= t.phonemes()[i - 1].end());
}

namespace {
// Samples [silent_from, ...) are silent.
class FakeAudio final : public SynthesizedAudio {
 public:
  explicit FakeAudio(SampleIndex silent_from) : silent_from_(silent_from) {}
  SampleIndex trailing_silence_start(SampleIndex from, SampleIndex to) const override {
    return std::clamp(silent_from_, from, to);
  }
  SampleIndex rise_start(SampleIndex, SampleIndex to, SampleIndex, double) const override { return to; }
  SampleIndex loudest(SampleIndex, SampleIndex to, SampleIndex) const override { return to; }
  SampleIndex approach_start(SampleIndex, SampleIndex to, SampleIndex, double) const override { return to; }

 private:
  SampleIndex silent_from_;
};
}  // namespace

TEST_CASE("a pause begins where the sound before it stops") {
  const std::string text = "long";
  std::vector<EngineEvent> events = {word(1, 4, 0), phoneme("l", 0), phoneme("ɔ", 1000), phoneme("ŋ", 3000),
                                     phoneme("", 6000)};
  SECTION("50 ms of trailing silence moves the pause back") {
    TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 22050);
    const FakeAudio audio(6000 - 1100);
    UtteranceTimeline t(1, 22050);
    t.append(b.add(events, 6500, &audio));
    t.append(b.finish(8000));
    CHECK(t.phonemes()[2].end() == 4900);
    CHECK(t.phonemes()[3].is_pause());
    CHECK(t.phonemes()[3].start == 4900);
    CHECK(t.words()[0].end() == 4900);
  }
  SECTION("under 10 ms of silence changes nothing") {
    TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 22050);
    const FakeAudio audio(6000 - 100);
    UtteranceTimeline t(1, 22050);
    t.append(b.add(events, 6500, &audio));
    t.append(b.finish(8000));
    CHECK(t.phonemes()[3].start == 6000);
  }
  SECTION("the phoneme keeps at least 5 ms") {
    TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 22050);
    const FakeAudio audio(0);
    UtteranceTimeline t(1, 22050);
    t.append(b.add(events, 6500, &audio));
    t.append(b.finish(8000));
    CHECK(t.phonemes()[2].duration == 110);
  }
}

TEST_CASE("a stop's closure and release are separate viseme spans; a lone PP opens at the release") {
  const std::string text = "apa ata";
  TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 22050);
  EngineEvent p = phoneme("p", 1000);
  p.closure = 600;  // closure 1000..1600, release 1600..2000
  EngineEvent t = phoneme("t", 4000);
  t.closure = 500;
  std::vector<EngineEvent> events = {phoneme("a", 0), p, phoneme("a", 2000), phoneme("", 3000), t, phoneme("a", 5000)};
  UtteranceTimeline tl(1, 22050);
  tl.append(b.add(events, 5500));
  tl.append(b.finish(6000));
  REQUIRE(tl.phonemes().size() == 6);
  CHECK(tl.phonemes()[1].start == 1000);
  CHECK(tl.phonemes()[1].closure == 600);
  CHECK(tl.phonemes()[1].release() == 1600);
  CHECK(tl.viseme_at(1200) == Viseme::PP);  // lips shut through the closure
  CHECK(tl.viseme_at(1700) == Viseme::aa);  // open at the release: the burst leads into the vowel
  CHECK(tl.viseme_segment_at(1700)->phoneme == 1);
  CHECK(tl.viseme_at(4200) == Viseme::DD);  // the tongue's closure ...
  CHECK(tl.viseme_at(4700) == Viseme::DD);  // ... and its release keep the stop's own shape
}

TEST_CASE("the pause rule's durations come from the mapping at the engine's rate") {
  const std::string text = "long";
  std::vector<EngineEvent> events = {word(1, 4, 0), phoneme("l", 0), phoneme("ɔ", 2000), phoneme("ŋ", 6000),
                                     phoneme("", 12000)};
  // At 44100 Hz, 10 ms is 441 samples: 400 samples of trailing silence do not move the pause.
  for (const auto& [silent_from, expected] : {std::pair<SampleIndex, SampleIndex>{12000 - 400, 12000},
                                              std::pair<SampleIndex, SampleIndex>{12000 - 500, 11500}}) {
    TimelineBuilder b(test::shipped_mapping(), "en-us", text, false, 44100);
    const FakeAudio audio(silent_from);
    UtteranceTimeline t(1, 44100);
    t.append(b.add(events, 13000, &audio));
    t.append(b.finish(14000));
    CHECK(t.phonemes()[3].start == expected);
  }
}

TEST_CASE("a language switch inside an utterance changes the mapping of the words that follow") {
  const std::string text = "мир y мир";
  TimelineBuilder b(test::shipped_mapping(), "ru", text, false, 22050);
  UtteranceTimeline t(1, 22050);
  // Russian "y" (ы) is ih; after a switch to English, "y" is the rounded vowel again.
  std::vector<EngineEvent> events = {phoneme("y", 0), phoneme("(en)", 100), phoneme("y", 100), phoneme("(ru)", 200),
                                     phoneme("y", 200)};
  t.append(b.add(events, 250));
  t.append(b.finish(300));
  REQUIRE(t.visemes().size() == 3);
  CHECK(t.visemes()[0].viseme == Viseme::ih);
  CHECK(t.visemes()[1].viseme == Viseme::ou);
  CHECK(t.visemes()[2].viseme == Viseme::ih);
}
