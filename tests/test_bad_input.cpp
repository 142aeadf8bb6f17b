// Bad input to the speech engine: a clear error or a sensible result, never a crash or hang.
// ctest-labels: speech
#include <catch2/catch.hpp>

#include <future>

#include "tests/support/test_support.hpp"

using namespace avspeech;

namespace {

SpeechRequest request(std::string text, bool ssml = false) {
  SpeechRequest r;
  r.text = std::move(text);
  r.ssml = ssml;
  return r;
}

std::string rejection(SpeechRequest r) {
  try {
    test::shared_engine().submit(std::move(r), nullptr);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// Cancels its utterance as soon as the first audio arrives.
class CancelOnFirstAudio final : public UtteranceConsumer {
 public:
  void on_timeline(UtteranceId, const TimelineChunk&) override {}
  bool on_audio(UtteranceId, std::span<const std::int16_t> samples, const std::atomic<bool>&) override {
    received += samples.size();
    return false;
  }
  void on_finished(UtteranceId, const SynthesisOutcome& outcome) override { done.set_value(outcome); }
  std::size_t received = 0;
  std::promise<SynthesisOutcome> done;
};

}  // namespace

TEST_CASE("requests that cannot be spoken are refused with the reason") {
  CHECK_THAT(rejection(request("")), Catch::Contains("empty"));
  CHECK_THAT(rejection(request("caf\xc3 au lait")), Catch::Contains("UTF-8"));
  CHECK_THAT(rejection(request("\xed\xa0\x80 surrogate")), Catch::Contains("UTF-8"));
  CHECK_THAT(rejection(request("overlong \xc0\xaf")), Catch::Contains("UTF-8"));
  CHECK_THAT(rejection(request(std::string("nul\0byte", 8))), Catch::Contains("NUL"));
  CHECK_THAT(rejection(request(std::string(2 << 20, 'a'))), Catch::Contains("limit"));
  SpeechRequest voice = request("hello");
  voice.voice = "xx-nowhere";
  CHECK_THAT(rejection(voice), Catch::Contains("unknown voice") && Catch::Contains("xx-nowhere"));
  SpeechRequest pitch = request("hello");
  pitch.pitch = 500;
  CHECK_THAT(rejection(pitch), Catch::Contains("pitch"));
  SpeechRequest volume = request("hello");
  volume.volume = -1;
  CHECK_THAT(rejection(volume), Catch::Contains("volume"));
}

TEST_CASE("texts with nothing to say finish cleanly") {
  for (const char* text : {"   \n\t  ", "?!.,;:", "...", "\xe2\x80\x8b"}) {
    INFO("text: \"" << text << "\"");
    const auto r = test::render(text);
    CHECK(r.outcome.end == SynthesisOutcome::End::completed);
    CHECK(r.timeline_error.empty());
    CHECK(r.timeline.finished());
    CHECK(r.timeline_before_audio);
  }
}

TEST_CASE("malformed SSML is spoken as well as it can be, or refused, never crashes") {
  for (const char* ssml : {"<speak>Hello <break time='abc'/> world", "<speak><unknown>Hi</unknown></speak>",
                           "<<<>>> & </speak>", "<speak><prosody rate='-50%'>slow</speak>",
                           "<speak><mark name=''/><mark/>text</speak>", "<speak><audio src='x.wav'/>Hi</speak>"}) {
    INFO("ssml: " << ssml);
    const auto r = test::render(request(ssml, true));
    CHECK(r.outcome.end != SynthesisOutcome::End::cancelled);
    if (r.outcome.end == SynthesisOutcome::End::failed) CHECK_FALSE(r.outcome.error.empty());
    CHECK(r.timeline_error.empty());
  }
}

TEST_CASE("a 1 MB text streams: its first audio comes before the rest is synthesized") {
  std::string text;
  while (text.size() < 1'000'000) text += "This sentence is part of a very long text that nobody will hear to the end. ";
  auto consumer = std::make_shared<CancelOnFirstAudio>();
  auto done = consumer->done.get_future();
  test::shared_engine().submit(request(text), consumer);
  const SynthesisOutcome outcome = done.get();
  CHECK(outcome.end == SynthesisOutcome::End::cancelled);
  // A million characters are hours of speech; cancelling after the first chunk stops within seconds of audio.
  CHECK(outcome.samples < 22050 * 10);
  CHECK(consumer->received > 0);
}

TEST_CASE("rates beyond eSpeak NG's exact range are capped at 449 wpm") {
  SpeechRequest fast = request("Speaking quickly is fine, within limits.");
  fast.rate_wpm = 10000;
  SpeechRequest capped = fast;
  capped.rate_wpm = 449;
  const auto a = test::render(fast);
  const auto b = test::render(capped);
  REQUIRE(a.outcome.end == SynthesisOutcome::End::completed);
  CHECK(a.timeline.phonemes().size() == b.timeline.phonemes().size());
  // eSpeak's output drifts slightly between calls of one process, so compare lengths loosely.
  CHECK(std::abs(static_cast<double>(a.samples.size()) - static_cast<double>(b.samples.size())) <
        0.05 * static_cast<double>(b.samples.size()));
}
