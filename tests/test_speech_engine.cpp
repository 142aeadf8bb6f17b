// The speech engine end to end with real eSpeak NG: words, sentences, marks, voices,
// queueing and cancellation.
// ctest-labels: speech
#include <catch2/catch.hpp>

#include <future>
#include <thread>

#include "tests/support/sample_texts.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;

TEST_CASE("words carry their text and sentences know whether they ask") {
  const auto r = test::render("Is this working? Yes, it is working well.");
  REQUIRE(r.outcome.end == SynthesisOutcome::End::completed);
  const auto& words = r.timeline.words();
  REQUIRE(words.size() >= 7);
  CHECK(words[0].text == "Is");
  CHECK(words[1].text == "this");
  CHECK(words[2].text == "working");
  const auto& sentences = r.timeline.sentences();
  REQUIRE(sentences.size() == 2);
  CHECK(sentences[0].question);
  CHECK_FALSE(sentences[1].question);
  CHECK(r.timeline.sentence_at(words[1].start)->question);
  CHECK_FALSE(r.timeline.sentence_at(words.back().start)->question);
  // Every phoneme has a viseme, and visemes tile the phonemes exactly.
  SampleIndex covered = 0;
  for (const auto& v : r.timeline.visemes()) covered += v.duration;
  SampleIndex phonemes = 0;
  for (const auto& p : r.timeline.phonemes()) phonemes += p.duration;
  CHECK(covered == phonemes);
}

TEST_CASE("SSML marks arrive at the word they precede") {
  SpeechRequest r;
  r.ssml = true;
  r.text = "<speak>Hello <mark name=\"wave\"/>wonderful world.</speak>";
  const auto out = test::render(r);
  REQUIRE(out.outcome.end == SynthesisOutcome::End::completed);
  REQUIRE(out.timeline.marks().size() == 1);
  const Mark& mark = out.timeline.marks()[0];
  CHECK(mark.name == "wave");
  const WordSegment* next = nullptr;
  for (const auto& w : out.timeline.words())
    if (w.text == "wonderful") next = &w;
  REQUIRE(next);
  CHECK(std::llabs(mark.position - next->start) <= ms_to_samples(5, out.sample_rate));
}

TEST_CASE("voices are listed with their languages and can be chosen") {
  const auto& voices = test::shared_engine().voices();
  REQUIRE(voices.size() > 50);
  const auto has = [&](const char* language) {
    return std::any_of(voices.begin(), voices.end(), [&](const VoiceInfo& v) {
      return std::find(v.languages.begin(), v.languages.end(), language) != v.languages.end();
    });
  };
  CHECK(has("en-us"));
  CHECK(has("de"));
  SpeechRequest german;
  german.text = "Guten Tag";
  german.voice = "de";
  const auto out = test::render(german);
  REQUIRE(out.outcome.end == SynthesisOutcome::End::completed);
  CHECK(out.timeline.phonemes().size() >= 6);
}

namespace {
class Recorder final : public UtteranceConsumer {
 public:
  explicit Recorder(std::function<void()> on_first_audio = {}) : on_first_audio_(std::move(on_first_audio)) {}
  void on_timeline(UtteranceId, const TimelineChunk&) override {}
  bool on_audio(UtteranceId, std::span<const std::int16_t>, const std::atomic<bool>&) override {
    if (on_first_audio_) std::exchange(on_first_audio_, {})();
    return true;
  }
  void on_finished(UtteranceId, const SynthesisOutcome& outcome) override { done.set_value(outcome); }
  std::promise<SynthesisOutcome> done;

 private:
  std::function<void()> on_first_audio_;
};
}  // namespace

TEST_CASE("queued and running utterances can be cancelled; the next one is normal") {
  SpeechEngine& engine = test::shared_engine();
  std::string long_text;
  for (int i = 0; i < 20; ++i) long_text += std::string(test::kParagraph) + " ";
  SpeechRequest long_request;
  long_request.text = long_text;

  UtteranceId running_id = 0;
  auto running = std::make_shared<Recorder>([&] { engine.cancel(running_id); });
  auto queued = std::make_shared<Recorder>();
  auto after = std::make_shared<Recorder>();
  auto running_done = running->done.get_future();
  auto queued_done = queued->done.get_future();
  auto after_done = after->done.get_future();

  running_id = engine.submit(long_request, running);
  const UtteranceId queued_id = engine.submit(long_request, queued);
  engine.cancel(queued_id);
  SpeechRequest short_request;
  short_request.text = "Still here.";
  engine.submit(short_request, after);

  const auto r = running_done.get();
  CHECK(r.end == SynthesisOutcome::End::cancelled);
  CHECK(r.samples < 22050 * 60);  // far less than the 25 minutes of the whole text
  CHECK(queued_done.get().end == SynthesisOutcome::End::cancelled);
  const auto a = after_done.get();
  CHECK(a.end == SynthesisOutcome::End::completed);
  CHECK(a.samples > 22050 / 2);
  CHECK(engine.pending() == 0);
}
