// The speech engine end to end with real eSpeak NG: words, sentences, marks, voices,
// queueing and cancellation, and ready-made (generated) utterances in the same queue.
// ctest-labels: speech
#include <catch2/catch.hpp>

#include <functional>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/speech_engine/synthesis/marks_after_full_stops.hpp"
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

TEST_CASE("words eSpeak NG speaks with the one before them stay in the text of the words") {
  // eSpeak NG 1.51 gives no WORD event for "the" here: "from the" becomes one word.
  const auto r = test::render("Hello from the kiosk. Is the face in sync?");
  REQUIRE(r.outcome.end == SynthesisOutcome::End::completed);
  std::string spoken;
  for (const auto& w : r.timeline.words()) spoken += (spoken.empty() ? "" : " ") + w.text;
  CHECK(spoken == "Hello from the kiosk Is the face in sync");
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
  // on_first_audio gets the utterance's id from the engine: the id submit() returns may not
  // be stored yet when the engine thread gets there.
  explicit Recorder(std::function<void(UtteranceId)> on_first_audio = {})
      : on_first_audio_(std::move(on_first_audio)) {}
  void on_timeline(UtteranceId, const TimelineChunk&) override {}
  bool on_audio(UtteranceId id, std::span<const std::int16_t>, const std::atomic<bool>&) override {
    if (on_first_audio_) std::exchange(on_first_audio_, {})(id);
    return true;
  }
  void on_finished(UtteranceId, const SynthesisOutcome& outcome) override { done.set_value(outcome); }
  std::promise<SynthesisOutcome> done;

 private:
  std::function<void(UtteranceId)> on_first_audio_;
};
}  // namespace

TEST_CASE("queued and running utterances can be cancelled; the next one is normal") {
  SpeechEngine& engine = test::shared_engine();
  std::string long_text;
  for (int i = 0; i < 20; ++i) long_text += std::string(test::kParagraph) + " ";
  SpeechRequest long_request;
  long_request.text = long_text;

  auto running = std::make_shared<Recorder>([&](UtteranceId id) { engine.cancel(id); });
  auto queued = std::make_shared<Recorder>();
  auto after = std::make_shared<Recorder>();
  auto running_done = running->done.get_future();
  auto queued_done = queued->done.get_future();
  auto after_done = after->done.get_future();

  engine.submit(long_request, running);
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

namespace {
// A ready-made utterance of `chunks` timeline chunks of `chunk_samples` each, with a mark at
// each chunk's start; sample s is s % 1000. `gap` > 0 makes every chunk after the first
// begin that much too late (a broken source).
class CountingSource final : public UtteranceSource {
 public:
  CountingSource(int sample_rate, int chunks, SampleIndex chunk_samples, SampleIndex gap = 0)
      : sample_rate_(sample_rate), chunks_(chunks), chunk_samples_(chunk_samples), gap_(gap) {}
  static std::int16_t value(SampleIndex s) { return static_cast<std::int16_t>(s % 1000); }
  SampleIndex length() const { return chunks_ * chunk_samples_; }

  int sample_rate() const override { return sample_rate_; }
  TimelineChunk next_timeline() override {
    TimelineChunk chunk;
    chunk.begin = next_ * chunk_samples_ + (next_ > 0 ? gap_ : 0);
    chunk.end = chunk.begin + chunk_samples_;
    chunk.marks.push_back({"chunk", chunk.begin});
    chunk.final = ++next_ == chunks_;
    return chunk;
  }
  void fill(SampleIndex from, std::span<std::int16_t> out) override {
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = value(from + static_cast<SampleIndex>(i));
  }

 private:
  int sample_rate_, chunks_;
  SampleIndex chunk_samples_, gap_;
  int next_ = 0;
};

// Writes down what the engine hands one utterance: started and finished into a log shared by
// several utterances (all on the engine's thread, read by the test after `done`), and checks
// that chunks follow each other, come before their audio, and (for generated audio) that the
// samples are the source's. `on_audio_hook` runs after each piece, with the samples so far.
class Journal final : public UtteranceConsumer {
 public:
  using Hook = std::function<void(UtteranceId, SampleIndex)>;
  Journal(std::string name, std::vector<std::string>& log, bool counting_samples, Hook on_audio_hook = {})
      : name_(std::move(name)), log_(log), counting_samples_(counting_samples), hook_(std::move(on_audio_hook)) {}

  void on_started(UtteranceId, int sample_rate, const VoiceInfo&) override {
    log_.push_back(name_ + " started");
    rate = sample_rate;
  }
  void on_timeline(UtteranceId, const TimelineChunk& chunk) override {
    if (chunk.begin != timeline_end) chunks_in_order = false;
    timeline_end = chunk.end;
    final_chunk = chunk.final;
    ++chunks;
  }
  bool on_audio(UtteranceId id, std::span<const std::int16_t> samples, const std::atomic<bool>& cancelled) override {
    if (cancelled) ++pieces_after_cancel;
    if (received + static_cast<SampleIndex>(samples.size()) > timeline_end) audio_before_timeline = true;
    if (counting_samples_)
      for (std::size_t i = 0; i < samples.size(); ++i)
        if (samples[i] != CountingSource::value(received + static_cast<SampleIndex>(i))) ++wrong_samples;
    received += static_cast<SampleIndex>(samples.size());
    ++pieces;
    if (hook_) hook_(id, received);
    saw_cancelled = cancelled;
    return true;  // a consumer that never waits need not look at the flag: the engine does
  }
  void on_finished(UtteranceId, const SynthesisOutcome& outcome) override {
    log_.push_back(name_ + " finished");
    done.set_value(outcome);
  }

  std::promise<SynthesisOutcome> done;
  int rate = 0, chunks = 0, pieces = 0, pieces_after_cancel = 0, wrong_samples = 0;
  SampleIndex timeline_end = 0, received = 0;
  bool chunks_in_order = true, final_chunk = false, audio_before_timeline = false, saw_cancelled = false;

 private:
  std::string name_;
  std::vector<std::string>& log_;
  bool counting_samples_;
  Hook hook_;
};
}  // namespace

TEST_CASE("a generated utterance takes its turn behind speech and plays like speech") {
  SpeechEngine& engine = test::shared_engine();
  std::vector<std::string> log;
  auto speech = std::make_shared<Journal>("speech", log, false);
  auto generated = std::make_shared<Journal>("generated", log, true);
  auto speech_done = speech->done.get_future();
  auto generated_done = generated->done.get_future();
  auto source = std::make_shared<CountingSource>(engine.sample_rate(), 3, 5000);

  SpeechRequest request;
  request.text = "First the speech, then the generated sound.";
  const UtteranceId speech_id = engine.submit(request, speech);
  const UtteranceId generated_id = engine.enqueue_generated(source, generated);
  CHECK(generated_id == speech_id + 1);  // numbered in the same sequence as speech

  CHECK(speech_done.get().end == SynthesisOutcome::End::completed);
  const SynthesisOutcome outcome = generated_done.get();
  CHECK(outcome.end == SynthesisOutcome::End::completed);
  CHECK(outcome.samples == source->length());
  CHECK(log ==
        std::vector<std::string>{"speech started", "speech finished", "generated started", "generated finished"});
  CHECK(generated->rate == engine.sample_rate());
  CHECK(generated->chunks == 3);
  CHECK(generated->chunks_in_order);
  CHECK(generated->final_chunk);
  CHECK_FALSE(generated->audio_before_timeline);
  CHECK(generated->received == source->length());
  CHECK(generated->wrong_samples == 0);
  CHECK(generated->pieces > generated->chunks);  // in pieces, not a whole chunk at a time
  CHECK(engine.pending() == 0);
}

TEST_CASE("a generated utterance is cancelled like speech: mid-way, and while it waits") {
  SpeechEngine& engine = test::shared_engine();
  const int rate = engine.sample_rate();
  std::vector<std::string> log;
  // The speech in front holds the engine at its first audio until the queue is set up.
  std::promise<void> release;
  auto gate = release.get_future().share();
  auto held = std::make_shared<Journal>("held", log, false, [gate](UtteranceId, SampleIndex) { gate.wait(); });
  // Ten chunks of a second each; it cancels itself once past its first chunk.
  auto playing = std::make_shared<Journal>("playing", log, true, [&engine, rate](UtteranceId id, SampleIndex so_far) {
    if (so_far > rate) engine.cancel(id);
  });
  auto waiting = std::make_shared<Journal>("waiting", log, true);
  auto after = std::make_shared<Journal>("after", log, false);
  auto held_done = held->done.get_future();
  auto playing_done = playing->done.get_future();
  auto waiting_done = waiting->done.get_future();
  auto after_done = after->done.get_future();
  auto long_source = std::make_shared<CountingSource>(rate, 10, rate);

  SpeechRequest request;
  request.text = "Hold on.";
  engine.submit(request, held);
  engine.enqueue_generated(long_source, playing);
  const UtteranceId waiting_id = engine.enqueue_generated(std::make_shared<CountingSource>(rate, 2, 1000), waiting);
  request.text = "Still here.";
  engine.submit(request, after);
  engine.cancel(waiting_id);
  release.set_value();

  CHECK(held_done.get().end == SynthesisOutcome::End::completed);
  const SynthesisOutcome mid_way = playing_done.get();
  CHECK(mid_way.end == SynthesisOutcome::End::cancelled);
  CHECK(mid_way.samples == playing->received);
  CHECK(mid_way.samples > rate);
  CHECK(mid_way.samples < long_source->length());
  CHECK(playing->chunks == 2);
  CHECK(playing->saw_cancelled);
  CHECK(playing->pieces_after_cancel == 0);  // nothing handed over once it was cancelled
  CHECK(playing->wrong_samples == 0);
  const SynthesisOutcome queued = waiting_done.get();
  CHECK(queued.end == SynthesisOutcome::End::cancelled);
  CHECK(queued.samples == 0);
  CHECK(after_done.get().end == SynthesisOutcome::End::completed);
  CHECK(log == std::vector<std::string>{"held started", "held finished", "playing started", "playing finished",
                                        "waiting finished", "after started", "after finished"});
  CHECK(engine.pending() == 0);


  // cancel_all, as stop and interrupt use it, stops one too.
  auto stopped =
      std::make_shared<Journal>("stopped", log, true, [&engine](UtteranceId, SampleIndex) { engine.cancel_all(); });
  auto stopped_done = stopped->done.get_future();
  engine.enqueue_generated(std::make_shared<CountingSource>(rate, 4, rate), stopped);
  CHECK(stopped_done.get().end == SynthesisOutcome::End::cancelled);
  CHECK(stopped->pieces == 1);
}

TEST_CASE("a generated utterance at another sample rate is refused; a broken one fails") {
  SpeechEngine& engine = test::shared_engine();
  std::vector<std::string> log;
  auto refused = std::make_shared<Journal>("refused", log, true);
  CHECK_THROWS_AS(engine.enqueue_generated(std::make_shared<CountingSource>(engine.sample_rate() * 2, 1, 100), refused),
                  std::invalid_argument);

  auto broken = std::make_shared<Journal>("broken", log, true);
  auto broken_done = broken->done.get_future();
  engine.enqueue_generated(std::make_shared<CountingSource>(engine.sample_rate(), 2, 1000, 10), broken);
  const SynthesisOutcome outcome = broken_done.get();
  CHECK(outcome.end == SynthesisOutcome::End::failed);
  CHECK(outcome.error.find("does not follow") != std::string::npos);
  CHECK(broken->received == 1000);  // the good first chunk was played
  CHECK(log == std::vector<std::string>{"broken started", "broken finished"});
}

TEST_CASE("a mark after a full stop is reported, where the sentence's sound ends") {
  // eSpeak NG 1.51 drops these itself; speech-dispatcher puts its resume marks there.
  SpeechRequest r;
  r.ssml = true;
  r.text = "<speak>Hello there.<mark name=\"after\"/> How are you. <mark name=\"spaced\"/>Fine? "
           "<mark name=\"question\"/>Good.<mark name=\"end\"/></speak>";
  const auto out = test::render(r);
  REQUIRE(out.outcome.end == SynthesisOutcome::End::completed);
  std::vector<std::string> names;
  for (const auto& m : out.timeline.marks()) names.push_back(m.name);
  CHECK(names == std::vector<std::string>{"after", "spaced", "question", "end"});
  // Each one between the sentences it stands between, and the words keep their text.
  std::string spoken;
  for (const auto& w : out.timeline.words()) spoken += (spoken.empty() ? "" : " ") + w.text;
  CHECK(spoken == "Hello there How are you Fine Good");
  REQUIRE(out.timeline.marks().size() == 4);
  const auto word_start = [&](const std::string& text) {
    for (const auto& w : out.timeline.words())
      if (w.text == text) return w.start;
    return SampleIndex{-1};
  };
  CHECK(out.timeline.marks()[0].position > word_start("there"));
  CHECK(out.timeline.marks()[0].position <= word_start("How"));
  CHECK(out.timeline.marks()[1].position > word_start("you"));
  CHECK(out.timeline.marks()[1].position <= word_start("Fine"));
}

TEST_CASE("marks move in front of a full stop, and nothing else moves") {
  const auto moved = [](std::string_view s) { return marks_before_full_stops(s); };
  CHECK(moved("One.<mark name=\"a\"/> Two.") == "One<mark name=\"a\"/>. Two.");
  CHECK(moved("One. <mark name=\"a\"/><mark name=\"b\"/>Two.") == "One<mark name=\"a\"/><mark name=\"b\"/>. Two.");
  CHECK(moved("Wait...<mark name=\"a\"/> now") == "Wait...<mark name=\"a\"/> now");  // kept there already
  CHECK(moved("One? <mark name=\"a\"/>Two") == "One? <mark name=\"a\"/>Two");
  CHECK(moved("<audio src=\"a.wav\"/>One.") == "<audio src=\"a.wav\"/>One.");  // a stop inside a tag
  CHECK(moved("One. <marker/>Two") == "One. <marker/>Two");                    // not a mark
  CHECK(moved("One.") == "One.");
  CHECK(moved("One.<mark name=\"a\"/></speak>") == "One.<mark name=\"a\"/></speak>");  // kept at the end
  CHECK(moved("One.<mark name=\"a\"/>") == "One.<mark name=\"a\"/>");
  const std::string text = "<speak>A.<mark name=\"x\"/> B. <mark name=\"y\"/> C.</speak>";
  CHECK(moved(text).size() == text.size());
}

TEST_CASE("punctuation is spoken by name as asked: none, the characters listed, or all") {
  const auto phonemes = [](SpokenPunctuation punctuation, const std::string& characters) {
    SpeechRequest r;
    r.text = "Wait, what? Yes: now.";
    r.punctuation = punctuation;
    r.punctuation_characters = characters;
    const auto out = test::render(r);
    REQUIRE(out.outcome.end == SynthesisOutcome::End::completed);
    std::size_t sounding = 0;
    for (const auto& p : out.timeline.phonemes()) sounding += p.is_pause() ? 0 : 1;
    return sounding;
  };
  const std::size_t none = phonemes(SpokenPunctuation::none, "");
  const std::size_t comma = phonemes(SpokenPunctuation::some, ",");
  const std::size_t unused = phonemes(SpokenPunctuation::some, "@");
  const std::size_t all = phonemes(SpokenPunctuation::all, "");
  INFO("sounding phonemes: none " << none << ", some(,) " << comma << ", some(@) " << unused << ", all " << all);
  CHECK(comma > none);   // "comma" said
  CHECK(unused == none);  // no @ in the text
  CHECK(all > comma);     // "question mark", "colon" and "full stop" too
  // And the setting does not stay with the library for the next request.
  CHECK(phonemes(SpokenPunctuation::none, "") == none);
}

TEST_CASE("one word of the timeline per word of the text, where eSpeak NG speaks two as one") {
  // eSpeak NG 1.51 gives one WORD event for "from the", "We shall" and "in the".
  const auto r = test::render("We shall meet in the hall from the kiosk.");
  REQUIRE(r.outcome.end == SynthesisOutcome::End::completed);
  std::vector<std::string> texts;
  for (const auto& w : r.timeline.words()) texts.push_back(w.text);
  CHECK(texts == std::vector<std::string>{"We", "shall", "meet", "in", "the", "hall", "from", "the", "kiosk"});
  // Each starts where one of its phonemes starts, and the words follow each other.
  const auto& words = r.timeline.words();
  for (std::size_t i = 0; i < words.size(); ++i) {
    INFO("word " << i << " " << words[i].text);
    CHECK(words[i].duration > 0);
    if (i > 0) CHECK(words[i].start >= words[i - 1].end());
  }
  const auto first_phoneme_of = [&](const WordSegment& w) -> std::string {
    for (const auto& p : r.timeline.phonemes())
      if (p.start == w.start) return p.ipa;
    return "?";
  };
  // The second word of each merged pair starts at its own first sound.
  CHECK(first_phoneme_of(words[1]) == "ʃ");   // shall
  CHECK(first_phoneme_of(words[4]) == "ð");   // the (in the)
  CHECK(first_phoneme_of(words[7]) == "ð");   // the (from the)
}
