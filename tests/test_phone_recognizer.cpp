// Phone recognition without a transcript (PocketSphinx's phone loop) on speech from festival,
// whose phone times are the ground truth: the share of 10 ms frames whose lip class (rest,
// closed, fricative, rounded, open, spread) matches festival's, and the share of p, b, m during
// which the lips are shown shut, must stay above the floors measured (data/speech/
// phone-recognition.json's note says where its figures come from). The PhonemeFinder contract
// too: events in order and never before settled(), settled() close behind the audio (the hold),
// finish() settling everything, skip_to() honoured, 16000 and 22050 Hz and pieces of any size
// giving the same lips, and long input cut into utterances without losing its phones.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/data_files.hpp"
#include "common/speech_engine/listen/pcm_decoder.hpp"
#include "common/speech_engine/listen/phone_recognizer.hpp"
#include "common/speech_engine/listen/phone_table.hpp"
#include "common/speech_engine/listen/pocketsphinx_decoder.hpp"
#include "tests/support/festival_speech.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/test_support.hpp"
#include "tests/support/temp_dir.hpp"

using namespace avspeech;
namespace fs = std::filesystem;

namespace {

constexpr int kEngineRate = 22050;
constexpr int kModelRate = 16000;

// Sentences other than the tuning paragraph's (Harvard sentences and one with many bilabials).
constexpr const char* kTestText =
    "Bob bought a big blue map before May. The birch canoe slid on the smooth planks. "
    "Glue the sheet to the dark blue background. A pot of tea helps to pass the evening. "
    "Smoky fires lack flame and heat. The box was thrown beside the parked truck.";

// The floors: what this test measured (the report it prints: 77.0 % of frames, kal 76.6, ked 76.4,
// slt 78.0 (75.8 before its voice was heard as high and warped, vocal_tract); lips shut in 61 of
// 66 p, b, m) less a margin for other builds of festival and
// PocketSphinx, and for the few bilabials (a miss is 1.5 points). Its truth is festival's own
// boundaries, 10-35 ms early against the sound: placing the events at their frames' windows
// (7.8 ms later) cost it 1-1.5 points that the sound's truth (bench/any_voice) gains.
constexpr double kVoiceClassFloor = 0.70;
constexpr double kClassFloor = 0.74;
constexpr double kBilabialFloor = 0.85;

const PhoneTable& phone_table() {
  static const PhoneTable table = PhoneTable::load(find_data_file("visemes/arpabet-ipa.json"));
  return table;
}

std::vector<std::int16_t> converted(const std::vector<std::int16_t>& in, int from_rate, int to_rate) {
  if (from_rate == to_rate) return in;
  std::vector<float> input(in.size()), output;
  for (std::size_t i = 0; i < in.size(); ++i) input[i] = static_cast<float>(in[i]) / 32768.0f;
  RateConverter(from_rate, to_rate).convert(input, true, output);
  std::vector<std::int16_t> out(output.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<std::int16_t>(std::lround(std::clamp(output[i], -1.0f, 32767.0f / 32768.0f) * 32768.0f));
  return out;
}

struct Spoken {
  std::string voice;
  test::FestivalSpeech festival;
};

// Festival's speech of `text` in each voice, the voices in parallel (festival's start-up is most
// of its time); made once per text for the run of this binary.
const std::vector<Spoken>& festival_speech(const std::string& text) {
  static std::map<std::string, std::vector<Spoken>> made;
  if (auto it = made.find(text); it != made.end()) return it->second;
  // Festival's files, removed when the binary exits (the samples are kept in memory).
  static const test::TempDir folder("avspeech_phone_recognizer");
  const fs::path dir = folder.path();
  std::vector<std::future<Spoken>> futures;
  for (const char* voice : {"kal", "ked", "slt"})
    futures.push_back(std::async(std::launch::async, [=] {
      return Spoken{voice, test::festival_say(text, voice, dir, std::string(voice) + std::to_string(made.size()))};
    }));
  std::vector<Spoken> spoken;
  for (auto& f : futures) spoken.push_back(f.get());
  return made[text] = std::move(spoken);
}

// ---- Scoring ---------------------------------------------------------------------------------

// What a face shows, coarsely: the lips' and jaw's shape. The tongue's visemes (DD, kk, nn) show
// lips apart and a jaw barely open, as E and ih do: one "spread" class.
enum class LipClass { rest, closed, fricative, rounded, open, spread };
constexpr std::array<const char*, 6> kClassNames{"rest", "closed", "fricative", "rounded", "open", "spread"};

LipClass class_of(Viseme v) {
  switch (v) {
    case Viseme::sil: return LipClass::rest;
    case Viseme::PP: return LipClass::closed;
    case Viseme::FF: case Viseme::TH: case Viseme::SS: case Viseme::CH: return LipClass::fricative;
    case Viseme::ou: case Viseme::oh: case Viseme::RR: return LipClass::rounded;
    case Viseme::aa: return LipClass::open;
    case Viseme::E: case Viseme::ih: case Viseme::DD: case Viseme::kk: case Viseme::nn: return LipClass::spread;
  }
  return LipClass::spread;
}

Viseme viseme_of_ipa(const std::string& ipa) { return test::shipped_mapping().map(ipa, "en-us").visemes.front(); }

std::string festival_ipa(const std::string& phone) {
  const auto ipa = phone_table().ipa(phone);
  if (!ipa) throw std::runtime_error("festival phone " + phone + " is not in arpabet-ipa.json");
  return *ipa;
}

// Festival's viseme for each 10 ms frame (the phone sounding at the frame's middle).
std::vector<Viseme> truth_frames(const test::FestivalSpeech& truth) {
  const double seconds = truth.phones.back().end_s;
  std::vector<Viseme> frames(static_cast<std::size_t>(seconds * 100), Viseme::sil);
  for (const auto& p : truth.phones) {
    const Viseme v = viseme_of_ipa(festival_ipa(p.phone));
    for (auto f = static_cast<std::size_t>(std::max(0.0, std::round(p.start_s * 100 - 0.5)));
         f < frames.size() && (static_cast<double>(f) + 0.5) / 100 < p.end_s; ++f)
      if ((static_cast<double>(f) + 0.5) / 100 >= p.start_s) frames[f] = v;
  }
  return frames;
}

// The events' viseme for each 10 ms frame.
std::vector<Viseme> output_frames(const std::vector<EngineEvent>& events, int rate, std::size_t count) {
  std::vector<Viseme> frames(count, Viseme::sil);
  std::size_t next = 0;
  Viseme current = Viseme::sil;
  for (std::size_t f = 0; f < count; ++f) {
    const auto middle = static_cast<SampleIndex>((static_cast<double>(f) + 0.5) * rate / 100);
    while (next < events.size() && events[next].sample <= middle) current = viseme_of_ipa(events[next++].name);
    frames[f] = current;
  }
  return frames;
}

struct Score {
  std::size_t frames = 0, matching = 0;
  std::size_t bilabials = 0, shut = 0;
  std::array<std::array<std::size_t, 6>, 6> confusion{};  // [truth][output]
  double class_share() const { return frames ? static_cast<double>(matching) / static_cast<double>(frames) : 0; }
  double bilabial_share() const { return bilabials ? static_cast<double>(shut) / static_cast<double>(bilabials) : 0; }
  void add(const Score& o) {
    frames += o.frames, matching += o.matching, bilabials += o.bilabials, shut += o.shut;
    for (std::size_t a = 0; a < 6; ++a)
      for (std::size_t b = 0; b < 6; ++b) confusion[a][b] += o.confusion[a][b];
  }
};

Score score(const std::vector<EngineEvent>& events, int rate, const test::FestivalSpeech& truth) {
  const std::vector<Viseme> expected = truth_frames(truth);
  const std::vector<Viseme> shown = output_frames(events, rate, expected.size());
  Score s;
  for (std::size_t f = 0; f < expected.size(); ++f) {
    const auto a = static_cast<std::size_t>(class_of(expected[f])), b = static_cast<std::size_t>(class_of(shown[f]));
    ++s.frames;
    s.matching += a == b;
    ++s.confusion[a][b];
  }
  for (const auto& p : truth.phones) {
    if (p.phone != "p" && p.phone != "b" && p.phone != "m") continue;
    ++s.bilabials;
    const auto first = static_cast<std::size_t>(std::round(p.start_s * 100));
    const std::size_t last = std::max(first + 1, static_cast<std::size_t>(std::round(p.end_s * 100)));
    bool closed = false;
    for (std::size_t f = first; f < last && f < shown.size(); ++f) closed = closed || shown[f] == Viseme::PP;
    s.shut += closed;
  }
  return s;
}

std::string percent(double share) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << 100 * share << " %";
  return s.str();
}

std::string confusion_table(const Score& s) {
  std::ostringstream out;
  out << "  truth \\ shown";
  for (const char* n : kClassNames) out << std::setw(10) << n;
  out << "\n";
  for (std::size_t a = 0; a < 6; ++a) {
    std::size_t total = 0;
    for (std::size_t b = 0; b < 6; ++b) total += s.confusion[a][b];
    out << std::setw(15) << kClassNames[a];
    for (std::size_t b = 0; b < 6; ++b)
      out << std::setw(10) << std::fixed << std::setprecision(1)
          << (total ? 100.0 * static_cast<double>(s.confusion[a][b]) / static_cast<double>(total) : 0.0);
    out << "   (" << total << " frames)\n";
  }
  return out.str();
}

// ---- Feeding ---------------------------------------------------------------------------------

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

struct Run {
  std::vector<EngineEvent> events;
  std::string contract_error;     // the first breach of PhonemeFinder's promises, if any
  SampleIndex most_unsettled = 0; // the largest (received - settled) once the hold has passed
  double cpu_s = 0;               // the recognizer's, on this thread
  bool warped = false;            // the voice heard as high (vocal_tract)
};

struct Feed {
  int rate = kModelRate;
  std::uint32_t seed = 1;
  std::size_t max_piece = 0;  // 0: pieces of 20 ms
  SampleIndex skip_at = -1, skip_until = -1;
  PhoneRecognizer::Options options;
};

Run recognize(const std::vector<std::int16_t>& audio, Feed feed) {
  Run run;
  PhoneRecognizer::Options options = feed.options;
  options.sample_rate = feed.rate;
  if (const char* tunables = std::getenv("AVSPEECH_PHONE_TUNABLES"); tunables && !options.data)
    options.data = PhoneRecognizer::load_data_files(tunables, find_data_file("visemes/arpabet-ipa.json"));
  const double began = thread_cpu_seconds();
  PhoneRecognizer recognizer(options);
  std::mt19937 random(feed.seed);
  std::uniform_int_distribution<std::size_t> random_piece(1, std::max<std::size_t>(1, feed.max_piece));
  const auto piece = [&] { return feed.max_piece ? random_piece(random) : static_cast<std::size_t>(feed.rate / 50); };
  SampleIndex settled = 0, last_event = -1;
  const auto fail = [&](const std::string& what) {
    if (run.contract_error.empty()) run.contract_error = what;
  };
  const auto check = [&](SampleIndex received, bool skipped) {
    const std::size_t before = run.events.size();
    recognizer.take(run.events);
    for (std::size_t i = before; i < run.events.size(); ++i) {
      const EngineEvent& e = run.events[i];
      if (e.type != EngineEvent::Type::phoneme) fail("an event other than a phoneme");
      if (e.sample < settled) fail("event at " + std::to_string(e.sample) + " before settled " + std::to_string(settled));
      if (e.sample < last_event) fail("events out of order at " + std::to_string(e.sample));
      if (skipped && e.sample < feed.skip_until) fail("event at " + std::to_string(e.sample) + " before the skip");
      last_event = e.sample;
    }
    const SampleIndex now = recognizer.settled();
    if (now < settled) fail("settled went back");
    settled = std::max(settled, now);
    if (received > feed.rate / 2) run.most_unsettled = std::max(run.most_unsettled, received - now);
  };
  bool skipped = false;
  for (std::size_t at = 0; at < audio.size();) {
    const std::size_t n = std::min(piece(), audio.size() - at);
    recognizer.add(std::span(audio).subspan(at, n));
    at += n;
    if (feed.skip_at >= 0 && !skipped && static_cast<SampleIndex>(at) >= feed.skip_at) {
      recognizer.skip_to(feed.skip_until);
      skipped = true;
    }
    check(static_cast<SampleIndex>(at), skipped);
  }
  recognizer.finish(static_cast<SampleIndex>(audio.size()));
  check(0, skipped);
  if (recognizer.settled() != static_cast<SampleIndex>(audio.size())) fail("settled() is not the end after finish()");
  for (const auto& e : run.events)
    if (e.sample >= static_cast<SampleIndex>(audio.size())) fail("an event at or past the end");
  run.cpu_s = thread_cpu_seconds() - began;
  run.warped = recognizer.warped();
  return run;
}

// The share of 10 ms frames whose lip class two runs agree on.
double agreement(const Run& a, int rate_a, const Run& b, int rate_b, double seconds) {
  const auto frames = static_cast<std::size_t>(seconds * 100);
  const auto fa = output_frames(a.events, rate_a, frames), fb = output_frames(b.events, rate_b, frames);
  std::size_t same = 0;
  for (std::size_t f = 0; f < frames; ++f) same += class_of(fa[f]) == class_of(fb[f]);
  return static_cast<double>(same) / static_cast<double>(frames);
}

// The shipped data with the tunables' text edited so.
std::shared_ptr<const PhoneRecognizer::Data> edited_data(const std::string& name,
                                                         const std::function<void(std::string&)>& edit) {
  std::ifstream in(find_data_file("speech/phone-recognition.json"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  edit(text);
  const fs::path file = fs::temp_directory_path() / ("avspeech_phone_tunables_" + std::to_string(::getpid()) + name + ".json");
  std::ofstream(file) << text;
  auto data = PhoneRecognizer::load_data_files(file, find_data_file("visemes/arpabet-ipa.json"));
  fs::remove(file);
  return data;
}

void replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("tunables: no " + from);
  text.replace(at, from.size(), to);
}

struct VoiceResult {
  std::string voice;
  int rate = 0;
  double seconds = 0;
  Run run;
  Score score;
};

// Each voice recognized on a thread of its own; kal at the model's rate, the others converted
// to the engine's (so both paths are measured).
std::vector<VoiceResult> recognize_voices(const std::vector<Spoken>& spoken) {
  std::vector<std::future<VoiceResult>> futures;
  for (const Spoken& s : spoken)
    futures.push_back(std::async(std::launch::async, [&s] {
      VoiceResult r;
      r.voice = s.voice;
      r.rate = s.voice == "kal" ? kModelRate : kEngineRate;
      const auto audio = converted(s.festival.samples, s.festival.format.sample_rate, r.rate);
      r.seconds = static_cast<double>(audio.size()) / r.rate;
      Feed feed;
      feed.rate = r.rate;
      r.run = recognize(audio, feed);
      r.score = score(r.run.events, r.rate, s.festival);
      return r;
    }));
  std::vector<VoiceResult> results;
  for (auto& f : futures) results.push_back(f.get());
  return results;
}

// The test sentences' results, made once for the run of this binary (two cases read them).
const std::vector<VoiceResult>& test_sentence_results() {
  static const std::vector<VoiceResult> results = recognize_voices(festival_speech(kTestText));
  return results;
}

std::vector<std::int16_t> first_seconds(const std::vector<std::int16_t>& audio, int rate, int seconds) {
  return {audio.begin(), audio.begin() + std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(audio.size()), std::ptrdiff_t{rate} * seconds)};
}

bool same_events(const Run& x, const Run& y) {
  if (x.events.size() != y.events.size()) return false;
  for (std::size_t i = 0; i < x.events.size(); ++i)
    if (x.events[i].sample != y.events[i].sample || x.events[i].name != y.events[i].name) return false;
  return true;
}

// The start of kal's test sentences at both rates, recognized once in plain 20 ms pieces: the
// reference the contract's cases compare with.
constexpr int kKalSeconds = 4;
struct KalRuns {
  std::vector<std::int16_t> at_16k, at_22k;
  Run plain_16k, plain_22k;
};

const KalRuns& kal_runs() {
  static const KalRuns runs = [] {
    KalRuns r;
    r.at_16k = first_seconds(festival_speech(kTestText).front().festival.samples, kModelRate, kKalSeconds);
    r.at_22k = converted(r.at_16k, kModelRate, kEngineRate);
    Feed at_22k;
    at_22k.rate = kEngineRate;
    auto a = std::async(std::launch::async, [&] { return recognize(r.at_22k, at_22k); });
    r.plain_16k = recognize(r.at_16k, Feed{});
    r.plain_22k = a.get();
    return r;
  }();
  return runs;
}

std::string report(const std::vector<VoiceResult>& results, Score& total) {
  std::ostringstream out;
  for (const auto& r : results) {
    total.add(r.score);
    out << r.voice << " at " << r.rate << " Hz, " << std::fixed << std::setprecision(1) << r.seconds
        << " s: lip class " << percent(r.score.class_share()) << " of frames, lips shut in "
        << r.score.shut << " of " << r.score.bilabials << " p/b/m (" << percent(r.score.bilabial_share())
        << "), most unsettled " << samples_to_ms(r.run.most_unsettled, r.rate) << " ms, CPU "
        << percent(r.run.cpu_s / r.seconds) << " of a core\n";
  }
  out << "all voices: lip class " << percent(total.class_share()) << ", lips shut in " << percent(total.bilabial_share())
      << " of " << total.bilabials << " p/b/m\n"
      << confusion_table(total);
  return out.str();
}

}  // namespace

TEST_CASE("the phone table gives festival's and PocketSphinx's phones as IPA, whatever their case") {
  const PhoneTable& table = phone_table();
  CHECK(table.ipa("AH") == "ʌ");
  CHECK(table.ipa("ah") == "ʌ");
  CHECK(table.ipa("DH") == "ð");
  CHECK(table.ipa("SIL") == "");
  CHECK(table.ipa("pau") == "");
  CHECK(table.ipa("+NSN+") == "");
  CHECK_FALSE(table.ipa("XYZ").has_value());
  PhoneTable changed = table;
  changed.set("ah", "ə");
  CHECK(changed.ipa("AH") == "ə");
  // Every phone festival's US voices use and every phone of the model maps to a viseme.
  for (const char* phone : {"aa", "ae", "ah", "ao", "aw", "ax", "ay", "b", "ch", "d", "dh", "eh", "er", "ey", "f", "g",
                            "hh", "ih", "iy", "jh", "k", "l", "m", "n", "ng", "ow", "oy", "p", "r", "s", "sh", "t",
                            "th", "uh", "uw", "v", "w", "y", "z", "zh"}) {
    INFO(phone);
    REQUIRE(table.ipa(phone).has_value());
    CHECK(test::shipped_mapping().map(*table.ipa(phone), "en-us").kind == MappedPhoneme::Kind::mapped);
  }
  CHECK_THROWS_AS(PhoneTable::load("/nonexistent/arpabet-ipa.json"), std::runtime_error);
}

TEST_CASE("the PocketSphinx decoder refuses bad options and reads its best path mid-utterance") {
  CHECK_THROWS_AS(PocketsphinxDecoder({"-no-such-option", "1"}), std::runtime_error);
  PhoneRecognizer::Options missing;
  missing.sample_rate = kModelRate;
  missing.model_dir = "/nonexistent/model";
  CHECK_THROWS_AS(PhoneRecognizer(missing), std::runtime_error);

  const std::string model = "/usr/share/pocketsphinx/model/en-us";
  const std::vector<std::string> arguments{"-hmm", model + "/en-us", "-allphone", model + "/en-us-phone.lm.bin",
                                           "-allphone_ci", "yes", "-remove_silence", "no"};
  CHECK_THROWS_AS(PocketsphinxDecoder(arguments, std::nullopt, PocketsphinxDecoder::MeanNormalization{0, 100, 0}),
                  std::invalid_argument);
  CHECK_THROWS_AS(PocketsphinxDecoder(arguments, std::nullopt, PocketsphinxDecoder::MeanNormalization{200, 100, 0}),
                  std::invalid_argument);
  // Normalizing here (the features then go to the search as features) or in PocketSphinx: the
  // same kind of path; with the model's mean held fixed, the same phones (99 % of the frames
  // measured: PocketSphinx's live normalization does not hold it quite fixed).
  PocketsphinxDecoder plain(arguments);
  PocketsphinxDecoder normalized(arguments, std::nullopt, PocketsphinxDecoder::MeanNormalization{1000, 5000, 45});
  for (PocketsphinxDecoder* d : {&plain, &normalized}) {
    REQUIRE(d->sample_rate() == kModelRate);
    REQUIRE(d->frame_rate() == 100);
    REQUIRE(d->window_samples() == 410);
  }
  const Spoken& kal = festival_speech(kTestText).front();
  REQUIRE(kal.festival.format.sample_rate == kModelRate);
  const std::vector<std::int16_t> audio = first_seconds(kal.festival.samples, kModelRate, 3);
  {
    PocketsphinxDecoder fixed(arguments, std::nullopt, PocketsphinxDecoder::MeanNormalization{1e6, 1e6, 0});
    for (PocketsphinxDecoder* d : {&plain, &fixed}) {
      d->start();
      d->process(audio);
      d->end();
    }
    const auto ours = fixed.best_path(), theirs = plain.best_path();
    const auto frames_alike = [](const std::vector<PocketsphinxDecoder::Segment>& a,
                                 const std::vector<PocketsphinxDecoder::Segment>& b) {
      int same = 0, frames = 0;
      for (const auto& s : a)
        for (int f = s.first_frame; f <= s.last_frame; ++f, ++frames)
          for (const auto& t : b)
            if (t.first_frame <= f && f <= t.last_frame) same += t.phone == s.phone;
      return frames ? static_cast<double>(same) / frames : 0.0;
    };
    CHECK(frames_alike(ours, theirs) >= 0.9);
  }
  for (PocketsphinxDecoder* d : {&plain, &normalized}) {
    for (int round = 0; round < 2; ++round) {  // a second utterance counts its frames from 0 again
      PocketsphinxDecoder& decoder = *d;  // each, as PocketSphinx normalizes and as it is normalized here
      decoder.start();
      decoder.process(std::span(audio).first(audio.size() / 2));
      const int searched = decoder.frames_searched();
      CHECK(searched > static_cast<int>(audio.size() / 2 / 160) - 10);
      const auto middle = decoder.best_path();
      REQUIRE(middle.size() > 10);
      CHECK(middle.front().first_frame == 0);
      // The backtrace starts from the last frame with a phone ending in it, a frame or two back.
      CHECK(middle.back().last_frame >= searched - 3);
      CHECK(middle.back().last_frame <= searched - 1);
      for (std::size_t i = 1; i < middle.size(); ++i) CHECK(middle[i].first_frame == middle[i - 1].last_frame + 1);
      decoder.process(std::span(audio).subspan(audio.size() / 2));
      decoder.end();
      const auto whole = decoder.best_path();
      CHECK(whole.front().first_frame == 0);
      // (The path ends with the last phone that ended: cut off mid-word, a few frames before.)
      CHECK(whole.back().last_frame >= static_cast<int>(audio.size() / 160) - 15);
      // The first half's phones, all but the last few, stay as the whole utterance has them.
      std::size_t kept = 0;
      for (std::size_t i = 0; i + 3 < middle.size(); ++i)
        kept += std::find(whole.begin(), whole.end(), middle[i]) != whole.end();
      CHECK(kept >= (middle.size() - 3) * 8 / 10);
    }
  }
}

TEST_CASE("a warp offered and taken decodes the warped features, every time; dropped, nothing changes") {
  const std::string model = "/usr/share/pocketsphinx/model/en-us";
  const std::vector<std::string> arguments{"-hmm", model + "/en-us", "-allphone", model + "/en-us-phone.lm.bin",
                                           "-allphone_ci", "yes", "-remove_silence", "no"};
  const PocketsphinxDecoder::MeanNormalization mean{1000, 5000, 45};
  const auto audio = first_seconds(festival_speech(kTestText).front().festival.samples, kModelRate, 3);
  // `warp`: offered right after the start; taken (at frame 0, or half-way) or dropped half-way.
  enum class Then { nothing, take_at_start, take_half_way, drop_half_way };
  int restarted_at = 0;
  const auto decode = [&](double warp, Then then) {
    PocketsphinxDecoder decoder(arguments, std::nullopt, mean);
    decoder.start();
    if (then != Then::nothing) decoder.offer_warp(warp);
    const auto half = std::span(audio).first(audio.size() / 2);
    decoder.process(half);
    if (then == Then::take_at_start) decoder.take_warp(0);
    if (then == Then::take_half_way) decoder.take_warp(restarted_at = decoder.frames_searched() / 2);
    if (then == Then::drop_half_way) decoder.drop_warp();
    CHECK(decoder.warp_offered() == false);
    decoder.process(std::span(audio).subspan(half.size()));
    decoder.end();
    return decoder.best_path();
  };
  const auto plain = decode(1.2, Then::nothing);
  const auto warped = decode(1.2, Then::take_at_start);
  CHECK(warped != plain);
  // Made again after a front end without a warp: sphinxbase re-reads a warp only when its
  // parameters differ from the last it read, and the unwarped one in between had left it off.
  CHECK(decode(1.2, Then::nothing) == plain);
  CHECK(decode(1.2, Then::take_at_start) == warped);
  CHECK(decode(1.2, Then::drop_half_way) == plain);
  // Taken half-way: a new utterance from there (its frames counted from it), warped to its end.
  const auto switched = decode(1.2, Then::take_half_way);
  REQUIRE(restarted_at > 50);
  REQUIRE_FALSE(switched.empty());
  CHECK(switched.front().first_frame == 0);
  CHECK(std::abs(restarted_at + switched.back().last_frame - warped.back().last_frame) <= 15);
  CHECK_THROWS_AS(PocketsphinxDecoder(arguments, std::nullopt, mean).take_warp(0), std::logic_error);
}

TEST_CASE("the phone loop read, or rewritten with a bonus of 0, decodes as -allphone does; a bonus favours its phones") {
  const std::string model = "/usr/share/pocketsphinx/model/en-us";
  const std::vector<std::string> common{"-hmm", model + "/en-us", "-allphone_ci", "yes", "-remove_silence", "no"};
  const auto audio = first_seconds(festival_speech(kTestText).front().festival.samples, kModelRate, 3);
  const auto decode = [&](std::vector<std::string> arguments, std::optional<PocketsphinxDecoder::PhoneLoop> loop) {
    PocketsphinxDecoder decoder(std::move(arguments), std::move(loop));
    decoder.start();
    decoder.process(audio);
    decoder.end();
    return decoder.best_path();
  };
  auto with_file = common;
  with_file.insert(with_file.end(), {"-allphone", model + "/en-us-phone.lm.bin"});
  const auto standard = decode(with_file, std::nullopt);
  const PocketsphinxDecoder::PhoneLoop plain{model + "/en-us-phone.lm.bin", {}};
  const PocketsphinxDecoder::PhoneLoop zero{model + "/en-us-phone.lm.bin", {{"P", 0.0}, {"B", 0.0}, {"M", 0.0}}};
  const PocketsphinxDecoder::PhoneLoop favoured{model + "/en-us-phone.lm.bin", {{"P", 2.0}, {"B", 2.0}, {"M", 2.0}}};
  CHECK(decode(common, plain) == standard);
  CHECK(decode(common, zero) == standard);
  const auto bilabial_frames = [](const std::vector<PocketsphinxDecoder::Segment>& path) {
    int frames = 0;
    for (const auto& s : path)
      if (s.phone == "P" || s.phone == "B" || s.phone == "M") frames += s.last_frame - s.first_frame + 1;
    return frames;
  };
  CHECK(bilabial_frames(decode(common, favoured)) > bilabial_frames(standard));
}

TEST_CASE("festival's voices are recognized online: lip classes and bilabial closures above the floors") {
  const std::vector<VoiceResult>& results = test_sentence_results();
  Score total;
  std::cout << report(results, total);
  const SampleIndex hold_ms = 120;  // data/speech/phone-recognition.json
  for (const auto& r : results) {
    INFO(r.voice << ": " << r.run.contract_error);
    CHECK(r.run.contract_error.empty());
    CHECK(r.score.class_share() >= kVoiceClassFloor);
    // The events are final within the hold, the decoder's lag (about 40 ms) and one update.
    CHECK(samples_to_ms(r.run.most_unsettled, r.rate) <= hold_ms + 100);
    // Well under a quarter of a core: at most 10 % (measured 4-6 %), with room for a busy machine.
    CHECK(r.run.cpu_s / r.seconds < 0.10);
  }
  CHECK(total.class_share() >= kClassFloor);
  CHECK(total.bilabial_share() >= kBilabialFloor);
}

TEST_CASE("pieces of any size give the same events, and 16000 and 22050 Hz the same lips") {
  const KalRuns& kal = kal_runs();
  Feed random16, random22;
  random16.max_piece = 3000;
  random16.seed = 7;
  random22.rate = kEngineRate;
  random22.max_piece = 50;
  random22.seed = 11;
  auto a = std::async(std::launch::async, [&] { return recognize(kal.at_16k, random16); });
  const Run r22 = recognize(kal.at_22k, random22);
  const Run r16 = a.get();
  for (const Run* r : {&kal.plain_16k, &kal.plain_22k, &r16, &r22}) {
    INFO(r->contract_error);
    CHECK(r->contract_error.empty());
  }
  // The best path is read at the same points of the audio however it comes.
  CHECK(same_events(kal.plain_16k, r16));
  const double pieces22 = agreement(kal.plain_22k, kEngineRate, r22, kEngineRate, kKalSeconds);
  const double rates = agreement(kal.plain_16k, kModelRate, kal.plain_22k, kEngineRate, kKalSeconds);
  std::cout << "random pieces at 22050 Hz: " << percent(pieces22) << " of frames alike; 16000 against 22050 Hz: "
            << percent(rates) << "\n";
  CHECK(pieces22 >= 0.98);  // the converter's output may differ in its last bits with its pieces
  CHECK(rates >= 0.90);

  // A woman's voice, whose features are warped from the pitch vote on: the switch too comes at
  // the same point of the audio however it comes.
  const auto& slt = festival_speech(kTestText).back().festival;
  const auto slt_16k = converted(first_seconds(slt.samples, slt.format.sample_rate, kKalSeconds),
                                 slt.format.sample_rate, kModelRate);
  const Run whole = recognize(slt_16k, Feed{});
  const Run pieces = recognize(slt_16k, random16);
  INFO(pieces.contract_error);
  CHECK(pieces.contract_error.empty());
  CHECK(whole.warped);
  CHECK(pieces.warped);
  CHECK(same_events(whole, pieces));
  CHECK_FALSE(kal.plain_16k.warped);
}

TEST_CASE("a decoder lent from the pool, given back and lent again, decodes as a new one does") {
  const KalRuns& kal = kal_runs();
  Feed pooled;
  pooled.options.decoders = std::make_shared<DecoderPool>();
  PhoneRecognizer::prepare(pooled.options);  // made in the background, as for a live capture
  const Run first = recognize(kal.at_16k, pooled);
  // Another voice in between, slt's, a woman's (its features warped from its pitch vote on): what
  // the decoder adapted to, and the warp it took, must not carry over.
  const auto& other = festival_speech(kTestText).back().festival;
  const Run between = recognize(first_seconds(other.samples, other.format.sample_rate, kKalSeconds),
                                [&] { Feed f = pooled; f.rate = other.format.sample_rate; return f; }());
  const Run again = recognize(kal.at_16k, pooled);
  CHECK(!between.events.empty());
  CHECK(between.warped);
  CHECK(same_events(first, kal.plain_16k));
  CHECK(same_events(again, kal.plain_16k));
}

TEST_CASE("skip_to: nothing before the point, and the phone sounding there starts at it") {
  const KalRuns& kal = kal_runs();
  const Run& reference = kal.plain_22k;
  // Ahead of what is settled (the look-ahead ran out): a little, and by more than the hold.
  for (const SampleIndex ahead : {SampleIndex{kEngineRate / 5}, SampleIndex{kEngineRate}}) {
    Feed feed;
    feed.rate = kEngineRate;
    feed.skip_at = kEngineRate * 3 / 2;
    feed.skip_until = feed.skip_at + ahead + 37;  // not on a frame boundary
    const Run run = recognize(kal.at_22k, feed);
    INFO("skip ahead by " << ahead << ": " << run.contract_error);
    CHECK(run.contract_error.empty());
    // An event exactly at the skip, none between the last before the skip and it.
    const auto at = std::find_if(run.events.begin(), run.events.end(),
                                 [&](const EngineEvent& e) { return e.sample >= feed.skip_until; });
    REQUIRE(at != run.events.end());
    CHECK(at->sample == feed.skip_until);
    if (at != run.events.begin()) CHECK(std::prev(at)->sample < feed.skip_at);
    // It names the phone the run without a skip has there, and the events after it are the same.
    std::string in_force;
    for (const auto& e : reference.events)
      if (e.sample <= feed.skip_until) in_force = e.name;
    CHECK(at->name == in_force);
    Run after_ref, after_run;
    for (const auto& e : reference.events)
      if (e.sample > feed.skip_until) after_ref.events.push_back(e);
    for (auto e = std::next(at); e != run.events.end(); ++e) after_run.events.push_back(*e);
    CHECK(same_events(after_ref, after_run));
  }
}

TEST_CASE("skip_to behind what is settled only drops the events not taken") {
  const Spoken& kal = festival_speech(kTestText).front();
  const auto audio = first_seconds(kal.festival.samples, kModelRate, kKalSeconds);
  PhoneRecognizer::Options options;
  options.sample_rate = kModelRate;
  PhoneRecognizer recognizer(options);
  recognizer.add(std::span(audio).first(kModelRate * 3));  // one piece: nothing taken yet
  const SampleIndex settled = recognizer.settled();
  REQUIRE(settled > kModelRate * 2);
  const SampleIndex until = settled - kModelRate / 2 + 13;
  recognizer.skip_to(until);
  CHECK(recognizer.settled() == settled);
  std::vector<EngineEvent> events;
  recognizer.take(events);
  REQUIRE_FALSE(events.empty());
  CHECK(events.front().sample == until);
  for (std::size_t i = 1; i < events.size(); ++i) CHECK(events[i].sample > events[i - 1].sample);
  recognizer.add(std::span(audio).subspan(kModelRate * 3));
  recognizer.finish(static_cast<SampleIndex>(audio.size()));
  CHECK(recognizer.settled() == static_cast<SampleIndex>(audio.size()));
  const std::size_t before = events.size();
  recognizer.take(events);
  CHECK(events.size() > before);
  for (std::size_t i = before; i < events.size(); ++i) CHECK(events[i].sample >= settled);
  // The phone at `until` and everything after it as without the skip.
  Run reference;
  std::string in_force;
  for (const auto& e : kal_runs().plain_16k.events) {
    if (e.sample <= until) in_force = e.name;
    if (e.sample > until) reference.events.push_back(e);
  }
  CHECK(events.front().name == in_force);
  Run after;
  after.events.assign(events.begin() + 1, events.end());
  CHECK(same_events(reference, after));
}

TEST_CASE("long input is cut into utterances, at its pauses or without one, and keeps its phones") {
  // The test sentences' runs are cut at the pauses between sentences (after 5 s); this one every
  // second whatever is spoken there.
  const KalRuns& kal = kal_runs();
  Feed forced;
  forced.options.data = edited_data("forced", [](std::string& t) {
    replace(t, "\"after_ms\": 5000", "\"after_ms\": 1000");
    replace(t, "\"pause_ms\": 150", "\"pause_ms\": 5000");
    replace(t, "\"max_ms\": 20000", "\"max_ms\": 1000");
  });
  const Run cut = recognize(kal.at_16k, forced);
  INFO(cut.contract_error);
  CHECK(cut.contract_error.empty());
  const double alike = agreement(kal.plain_16k, kModelRate, cut, kModelRate, kKalSeconds);
  std::cout << "cut every second regardless of pauses: " << percent(alike) << " of frames as in one utterance\n";
  CHECK(alike >= 0.9);  // 98 % measured: the utterance cut goes on with the same features
  // The forced cuts' leading silence (PocketSphinx starts each utterance in SIL) is not shown.
  const auto rests = [](const Run& r) {
    return std::count_if(r.events.begin(), r.events.end(), [](const EngineEvent& e) { return e.name.empty(); });
  };
  CHECK(rests(cut) <= rests(kal.plain_16k) + 1);
}

// The figures data/speech/phone-recognition.json gives: the paragraph of sample_texts.hpp in
// each voice (about 90 s each, so utterances are cut too). Run it by name:
//   test_phone_recognizer "[.tuning]"   (AVSPEECH_PHONE_TUNABLES=file tries other values)
TEST_CASE("tuning figures on a long paragraph", "[.tuning]") {
  const std::vector<VoiceResult> results = recognize_voices(festival_speech(test::kParagraph));
  Score total;
  std::cout << report(results, total);
}
