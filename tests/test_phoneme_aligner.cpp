// PhonemeAligner on hand-made chunks: pairing eSpeak NG's phoneme starts (output hooks)
// with its PHONEME events, dropping repeated starts, each class's rule, words and marks
// moving with the phoneme after them, and the hold-back bound (settled) never passed.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <tuple>

#include "common/speech_engine/synthesis/phoneme_aligner.hpp"
#include "common/speech_engine/synthesis/spectral_envelope.hpp"

using namespace avspeech;
using Type = EngineEvent::Type;
using Kind = PhonemeStart::Kind;

namespace {

EngineEvent phoneme(const char* ipa, SampleIndex at) { return {Type::phoneme, at, 0, 0, ipa}; }
EngineEvent word(int position, int length, SampleIndex at) { return {Type::word, at, position, length, {}}; }
EngineEvent mark(const char* name, SampleIndex at) { return {Type::mark, at, 0, 0, name}; }
PhonemeStart start(const char* mnemonic, int kind, SampleIndex at) { return {mnemonic, kind, at}; }

// Audio whose level rises at `rise`, whose spectrum starts moving toward a later sound's at
// `approach` (if given), and which is silent nowhere.
class RisingAudio final : public SynthesizedAudio {
 public:
  explicit RisingAudio(SampleIndex rise, std::optional<SampleIndex> approach = std::nullopt)
      : rise_(rise), approach_(approach) {}
  SampleIndex trailing_silence_start(SampleIndex, SampleIndex to) const override { return to; }
  SampleIndex rise_start(SampleIndex from, SampleIndex to, SampleIndex, double) const override {
    ++calls;
    return std::clamp(rise_, from, to);
  }
  SampleIndex loudest(SampleIndex, SampleIndex to, SampleIndex) const override { return to; }  // risen, it stays
  SampleIndex approach_start(SampleIndex from, SampleIndex to, SampleIndex target, double) const override {
    approached = {from, to, target};
    return approach_ ? std::clamp(*approach_, from, to) : to;
  }
  mutable int calls = 0;
  mutable std::tuple<SampleIndex, SampleIndex, SampleIndex> approached{-1, -1, -1};  // the last search's from, to, target

 private:
  SampleIndex rise_;
  std::optional<SampleIndex> approach_;
};

struct Run {
  std::vector<EngineEvent> out;
  std::vector<SampleIndex> settled_after_chunk;
};

// Feeds chunks of (starts, events, audio_end) and finishes at `end`.
Run run(PhonemeAligner& aligner, const std::vector<std::tuple<std::vector<PhonemeStart>, std::vector<EngineEvent>, SampleIndex>>& chunks,
        SampleIndex end, const SynthesizedAudio* audio = nullptr, bool lost = false) {
  Run r;
  for (const auto& [starts, events, audio_end] : chunks) {
    EngineChunk c{{}, events, starts, lost};
    aligner.add(c, audio_end, audio, r.out);
    r.settled_after_chunk.push_back(aligner.settled());
  }
  aligner.finish(end, audio, r.out);
  return r;
}

const EngineEvent& only(const std::vector<EngineEvent>& out, const char* ipa) {
  const auto n = std::count_if(out.begin(), out.end(), [&](const EngineEvent& e) { return e.name == ipa; });
  REQUIRE(n == 1);
  return *std::find_if(out.begin(), out.end(), [&](const EngineEvent& e) { return e.name == ipa; });
}

}  // namespace

TEST_CASE("repeated starts are dropped and starts pair with events one to one") {
  // "Papa": p's start at 0 (repeated twice, as eSpeak NG does when its queue was full), its
  // event (release) at 1080; ɑː starts and is heard at 1800.
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  const Run r = run(a,
                    {{{start("p", Kind::stop, 0), start("p", Kind::stop, 0), start("p", Kind::stop, 0)},
                      {phoneme("p", 1080)}, 1103},
                     {{start("A:", Kind::vowel, 1800), start("A:", Kind::vowel, 1800)}, {phoneme("ɑː", 1800)}, 2206}},
                    2500);
  CHECK(a.repeats_dropped() == 3);
  CHECK(a.unpaired_events() == 0);
  REQUIRE(r.out.size() == 2);
  CHECK(r.out[0].name == "p");
  CHECK(r.out[0].sample == 0);       // the closure starts where the sound stops
  CHECK(r.out[0].closure == 1080);   // the release is at the event
  CHECK(r.out[1].name == "ɑː");
  CHECK(r.out[1].sample == 1800);    // after a stop a vowel is heard from its event
  CHECK(r.out[1].closure == 0);
}

TEST_CASE("the same symbol twice in a row at different samples is two phonemes, not a repeat") {
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  const Run r = run(a, {{{start("s", Kind::fricative, 100), start("s", Kind::fricative, 900)},
                         {phoneme("s", 100), phoneme("s", 1000)}, 1500}},
                    2000);
  CHECK(a.repeats_dropped() == 0);
  CHECK(a.unpaired_events() == 0);
  REQUIRE(r.out.size() == 2);
  CHECK(r.out[1].sample == 1000);  // a fricative starts where its frication does: its event
}

TEST_CASE("each class of sound starts where its rule says") {
  const RisingAudio audio(5400, 1700);
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  // l aɪ: the vowel's onset transition starts 700 samples before its event, and the l's own
  // frames glide toward it from 1700: the vowel starts where its spectrum starts coming.
  // n ɪ: the vowel's start coincides with the nasal's; its sound rises out of the murmur at 5400.
  // ʊ d æ: a voiced stop whose event is its closure; its release is where the level rises.
  const RisingAudio audio2(9000);
  const Run r = run(a,
                    {{{start("l", Kind::liquid, 1000), start("aI", Kind::vowel, 2000)},
                      {phoneme("l", 1000), phoneme("aɪ", 2700)}, 3000},
                     {{start("n", Kind::nasal, 4000), start("I", Kind::vowel, 4800)},
                      {phoneme("n", 4800), phoneme("ɪ", 5800)}, 6000},
                     {{start("f", Kind::fricative, 6500)}, {phoneme("f", 6700)}, 7000}},
                    8000, &audio);
  CHECK(only(r.out, "l").sample == 1000);
  CHECK(only(r.out, "aɪ").sample == 1700);  // where the sound starts moving toward it, not the transition's end
  // Searched within the l once it has had its minimum (441 samples), toward the vowel's event.
  CHECK(audio.approached == std::tuple<SampleIndex, SampleIndex, SampleIndex>{1441, 2700, 2700});
  CHECK(only(r.out, "n").sample == 4000);   // a nasal from its start, before its event
  CHECK(only(r.out, "ɪ").sample == 5400);   // out of the murmur, found in the audio
  CHECK(only(r.out, "f").sample == 6700);   // a fricative from its event (a short silence precedes it)
  CHECK(audio.calls == 1);

  PhonemeAligner b({220, 3, 772, 1.5, 441});
  const Run v = run(b,
                    {{{start("U", Kind::vowel, 7000), start("d", Kind::voiced_stop, 8000), start("a", Kind::vowel, 9300)},
                      {phoneme("ʊ", 7000), phoneme("d", 8000), phoneme("æ", 9300)}, 10000}},
                    11000, &audio2);
  CHECK(only(v.out, "d").sample == 8000);
  CHECK(only(v.out, "d").closure == 1000);  // the voice bar until the level rises at 9000
  CHECK(only(v.out, "æ").sample == 9300);
}

TEST_CASE("an m next to another nasal takes at least its minimum of their murmur from that nasal") {
  // de "einen Mann": n's start at 0, m's at 1000 (where the murmur changes), the vowel's start
  // at the m's too and its event at 2000. The level steps up into the m's murmur at 1000 and
  // rises into the vowel at 1100: searched from one window (220) after the m's start, the
  // vowel starts at 1220 and the m has 220 samples; its minimum is 500, taken from the n.
  const RisingAudio audio(1100);
  PhonemeAligner a({220, 3, 500, 1.5, 441});
  const Run r = run(a,
                    {{{start("n", Kind::nasal, 0), start("m", Kind::nasal, 1000)},
                      {phoneme("n", 200), word(7, 4, 900), phoneme("m", 1000)}, 1500},
                     {{start("a", Kind::vowel, 1000)}, {phoneme("a", 2000)}, 2500}},
                    3000, &audio);
  REQUIRE(r.out.size() == 4);
  CHECK(r.out[0].name == "n");
  CHECK(r.out[0].sample == 0);
  CHECK(r.out[1].type == Type::word);
  CHECK(r.out[1].sample == 720);  // the word starts with its m, where the m now starts
  CHECK(r.out[2].name == "m");
  CHECK(r.out[2].sample == 1220 - 500);
  CHECK(r.out[3].name == "a");
  CHECK(r.out[3].sample == 1220);  // the vowel's rise stays where it was
  CHECK(r.settled_after_chunk[0] == 0);  // the n is held until the m's end is known

  // m n: the m first, too short; the n gives. A murmur shorter than twice the minimum is
  // halved. Two non-bilabial nasals (n ŋ) stay as they are.
  PhonemeAligner b({220, 3, 500, 1.5, 441});
  const Run mn = run(b,
                     {{{start("m", Kind::nasal, 0), start("n", Kind::nasal, 100), start("i", Kind::vowel, 700)},
                       {phoneme("m", 0), phoneme("n", 100), phoneme("i", 700)}, 1000}},
                     1200, nullptr);
  CHECK(only(mn.out, "m").sample == 0);
  CHECK(only(mn.out, "n").sample == 350);  // half of the 700 samples of murmur
  PhonemeAligner c({220, 3, 500, 1.5, 441});
  const Run nng = run(c,
                      {{{start("n", Kind::nasal, 0), start("N", Kind::nasal, 100), start("i", Kind::vowel, 700)},
                        {phoneme("n", 0), phoneme("ŋ", 100), phoneme("i", 700)}, 1000}},
                      1200, nullptr);
  CHECK(only(nng.out, "ŋ").sample == 100);
}

TEST_CASE("a voiced stop before a pause is released at its burst, not searched into the silence") {
  // ɛ d "": the d's voice bar from 1000, its burst at 1800, silent from 2500, the pause's event
  // at 3000. The level's loudest point is the burst; the release is the rise into it.
  class BurstThenSilence final : public SynthesizedAudio {
   public:
    SampleIndex trailing_silence_start(SampleIndex from, SampleIndex to) const override { return std::clamp<SampleIndex>(2500, from, to); }
    SampleIndex rise_start(SampleIndex from, SampleIndex to, SampleIndex, double) const override {
      // Into the silence the level falls: no rise ends there.
      return to >= 1800 && to <= 2500 ? std::clamp<SampleIndex>(1780, from, to) : to;
    }
    SampleIndex loudest(SampleIndex from, SampleIndex to, SampleIndex) const override { return std::clamp<SampleIndex>(1800, from, to); }
    SampleIndex approach_start(SampleIndex, SampleIndex to, SampleIndex, double) const override { return to; }
  } audio;
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  const Run r = run(a,
                    {{{start("E", Kind::vowel, 0), start("d", Kind::voiced_stop, 1000), start("_", Kind::pause, 3000)},
                      {phoneme("ɛ", 0), phoneme("d", 1000), phoneme("", 3000)}, 3500}},
                    4000, &audio);
  CHECK(only(r.out, "d").sample == 1000);
  CHECK(only(r.out, "d").closure == 780);
}

TEST_CASE("words, sentences and marks start with the phoneme after them") {
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  // A word whose first sound is a stop: eSpeak NG reports the word at 500, its p's closure
  // starts at 400 (the mark of the stop comes before the word's event).
  const Run r = run(a, {{{start("@", Kind::vowel, 0), start("p", Kind::stop, 400), start("I", Kind::vowel, 900)},
                         {phoneme("ə", 0), mark("m", 500), word(3, 4, 500), phoneme("p", 800), phoneme("ɪ", 900)}, 1000}},
                    1500);
  std::vector<std::string> order;
  for (const auto& e : r.out) order.push_back(e.type == Type::phoneme ? e.name : e.type == Type::word ? "W" : "M");
  CHECK(order == std::vector<std::string>{"ə", "M", "W", "p", "ɪ"});
  CHECK(r.out[1].sample == 400);
  CHECK(r.out[2].sample == 400);
  CHECK(r.out[3].sample == 400);
  CHECK(r.out[3].closure == 400);
}

TEST_CASE("nothing handed out later lies before what settled() said") {
  const RisingAudio audio(2300);
  // Chunk by chunk, to know what each chunk emitted.
  PhonemeAligner b({220, 3, 772, 1.5, 441});
  std::vector<EngineEvent> out;
  const std::vector<std::tuple<std::vector<PhonemeStart>, std::vector<EngineEvent>, SampleIndex>> chunks = {
      {{start("@", Kind::vowel, 0)}, {phoneme("ə", 0)}, 1000},
      {{start("m", Kind::nasal, 1500)}, {}, 2000},
      {{start("A", Kind::vowel, 2100)}, {word(1, 2, 2000), phoneme("m", 2100)}, 2200},
      {{}, {phoneme("ɑ", 2600)}, 3000},
      {{start("t", Kind::stop, 3200)}, {phoneme("t", 3600)}, 4000}};
  std::vector<SampleIndex> bounds;
  for (const auto& [starts, events, end] : chunks) {
    const std::size_t before = out.size();
    for (const SampleIndex bound : bounds)
      for (std::size_t i = before; i < out.size(); ++i) CHECK(out[i].sample >= bound);
    b.add({{}, events, starts, false}, end, &audio, out);
    for (const SampleIndex bound : bounds)
      for (std::size_t i = before; i < out.size(); ++i) CHECK(out[i].sample >= bound);
    bounds.push_back(b.settled());
  }
  const std::size_t before = out.size();
  b.finish(4500, &audio, out);
  for (const SampleIndex bound : bounds)
    for (std::size_t i = before; i < out.size(); ++i) CHECK(out[i].sample >= bound);
  CHECK(bounds[1] == 0);     // ə waits for the start of what follows it
  CHECK(bounds[2] == 1500);  // m's start came before its event: nothing after it is final yet
  // And the refined positions never go backwards.
  for (std::size_t i = 1; i < out.size(); ++i) CHECK(out[i].sample >= out[i - 1].sample);
  CHECK(only(out, "m").sample == 1500);
  CHECK(only(out, "ɑ").sample == 2300);
}

TEST_CASE("without starts (lost, or a generator that bypasses the hooks) events stay where they are") {
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  const Run r = run(a, {{{start("p", Kind::stop, 0)}, {phoneme("p", 1080), phoneme("ɑː", 1800)}, 2206}}, 2500, nullptr,
                    true);
  REQUIRE(r.out.size() == 2);
  CHECK(r.out[0].sample == 1080);
  CHECK(r.out[0].closure == 0);
  CHECK(a.unpaired_events() == 2);
}

TEST_CASE("a liquid that glides toward its vowel from its first frame keeps its minimum") {
  const RisingAudio audio(0, 1000);  // the spectrum moves toward the vowel from the l's start on
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  const Run r = run(a,
                    {{{start("l", Kind::liquid, 1000), start("aI", Kind::vowel, 2000)},
                      {phoneme("l", 1000), phoneme("aɪ", 2700)}, 3000}},
                    4000, &audio);
  CHECK(only(r.out, "l").sample == 1000);
  CHECK(only(r.out, "aɪ").sample == 1441);  // not 1000, where the l would vanish

  PhonemeAligner b({220, 3, 772, 1.5, 441});  // a liquid shorter than its minimum keeps eSpeak NG's vowel event
  const Run s = run(b,
                    {{{start("l", Kind::liquid, 1000), start("aI", Kind::vowel, 1200)},
                      {phoneme("l", 1000), phoneme("aɪ", 1300)}, 3000}},
                    4000, &audio);
  CHECK(only(s.out, "aɪ").sample == 1300);

  // ru "n ʲ i": eSpeak NG reports the palatalization as a liquid of its own that starts where
  // the vowel does; a lone modifier is no liquid, so the vowel keeps its start.
  PhonemeAligner c({220, 3, 772, 1.5, 441}, [](const std::string& ipa) { return ipa == "ʲ"; });
  const Run p = run(c,
                    {{{start("n", Kind::nasal, 0), start("'", Kind::liquid, 1000), start("i", Kind::vowel, 1000)},
                      {phoneme("n", 900), phoneme("ʲ", 1000), phoneme("i", 1900)}, 3000}},
                    4000, &audio);
  CHECK(only(p.out, "i").sample == 1000);
}

TEST_CASE("a start after its event is not that event's; eSpeak NG's unnamed sounds") {
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  // ";" (a liquid eSpeak NG reports as "") shares its start with the vowel after it: it is
  // dropped. A vowel reported as "" (Russian's unstressed schwa) becomes ə.
  const Run r = run(a, {{{start("I2", Kind::vowel, 0), start(";", Kind::liquid, 1000), start("oU", Kind::vowel, 1000),
                          start("@-", Kind::vowel, 3000)},
                         {phoneme("ɪ", 0), phoneme("", 1000), phoneme("oʊ", 1500), phoneme("", 3000)}, 3500}},
                    4000);
  std::vector<std::string> names;
  for (const auto& e : r.out) names.push_back(e.name);
  CHECK(names == std::vector<std::string>{"ɪ", "oʊ", "ə"});
  CHECK(only(r.out, "oʊ").sample == 1000);

  PhonemeAligner b({220, 3, 772, 1.5, 441});
  const Run late = run(b, {{{start("x", Kind::fricative, 900)}, {phoneme("s", 500), phoneme("x", 900)}, 1000}}, 1200);
  CHECK(b.unpaired_events() == 1);
  CHECK(late.out[0].sample == 500);
  CHECK(late.out[1].sample == 900);
}

TEST_CASE("a phoneme twice at one sample shares its start; an extra \"\" event gives back the start it took") {
  // Latin "ll": two l events at one sample, whose identical starts look like a repeat.
  PhonemeAligner a({220, 3, 772, 1.5, 441});
  const Run r = run(a, {{{start("l", Kind::liquid, 100), start("l", Kind::liquid, 100), start("a", Kind::vowel, 500)},
                         {phoneme("l", 100), phoneme("l", 100), phoneme("a", 600)}, 1000}},
                    1200);
  CHECK(a.unpaired_events() == 0);
  REQUIRE(r.out.size() == 3);
  CHECK(r.out[2].sample == 500);  // still paired in order: the vowel after l from its transition

  // Mandarin: a "" event with no start of its own before s., at s.'s start.
  PhonemeAligner b({220, 3, 772, 1.5, 441});
  const Run m = run(b, {{{start("s.", Kind::fricative, 1000), start("i.", Kind::vowel, 2000)},
                         {phoneme("", 1000), phoneme("s.", 1200), phoneme("i.", 2000)}, 2500}},
                    3000);
  CHECK(b.unpaired_events() == 0);
  REQUIRE(m.out.size() == 3);
  CHECK(m.out[1].name == "s.");
  CHECK(m.out[1].sample == 1200);
  CHECK(m.out[2].sample == 2000);
}

TEST_CASE("the spectral envelope's power spectrum is the Hann-windowed DFT's, bin by bin, at any window length") {
  std::mt19937 random(7);
  std::uniform_int_distribution<int> sample(-20000, 20000);
  for (const std::size_t window : {220, 221, 256, 441}) {
    const SpectralEnvelope envelope(22050, window);
    std::vector<std::int16_t> audio(window + 50);
    for (auto& s : audio) s = static_cast<std::int16_t>(sample(random));
    const std::size_t begin = 37;
    const SpectralEnvelope::Shape shape = envelope.at(audio, begin);
    CHECK(shape.size() == 14);
    const std::vector<double>& power = envelope.last_power();
    REQUIRE(!power.empty());
    double largest = 0;
    for (const double p : power) largest = std::max(largest, p);
    for (std::size_t b = 0; b < power.size(); ++b) {
      const std::size_t k = envelope.first_bin() + b;
      double re = 0, im = 0;
      for (std::size_t n = 0; n < window; ++n) {
        const double hann = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(n) / static_cast<double>(window));
        const double phase = 2 * std::numbers::pi * static_cast<double>(k * n % window) / static_cast<double>(window);
        re += hann * audio[begin + n] * std::cos(phase);
        im -= hann * audio[begin + n] * std::sin(phase);
      }
      INFO("window " << window << ", bin " << k);
      CHECK(std::abs(power[b] - (re * re + im * im)) <= 1e-5 * largest);  // float FFT against double sums
    }
  }
  // A tone at a bin's frequency: that bin holds the most power.
  const std::size_t window = 220;
  const SpectralEnvelope envelope(22050, window);
  const std::size_t k = envelope.first_bin() + 10;
  std::vector<std::int16_t> tone(window);
  for (std::size_t n = 0; n < window; ++n)
    tone[n] = static_cast<std::int16_t>(10000 * std::cos(2 * std::numbers::pi * static_cast<double>(k * n) / static_cast<double>(window)));
  (void)envelope.at(tone, 0);
  const auto& power = envelope.last_power();
  CHECK(static_cast<std::size_t>(std::max_element(power.begin(), power.end()) - power.begin()) == 10);
}
