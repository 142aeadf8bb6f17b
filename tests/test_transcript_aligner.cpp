// The transcript aligner on speech from festival (another synthesizer, whose phone times are
// known): eSpeak NG's rendition of the same text warped onto it, online, within the look-ahead.
// Boundaries are compared with festival's by matching the two phone strings (edit distance
// over IPA, data/visemes/arpabet-ipa.json, and classes); the medians and 90th percentiles of
// the phone starts' errors must stay below floors measured here (with a margin). And the
// contract of PhonemeFinder: events in order and never before settled(), the look-ahead bounded
// by look_ahead(), pieces of any size giving the same events, skip_to honoured, and a
// transcript that is not what is spoken flagged while the right one is not.
//
// The hidden cases ("[.evaluation]": the whole sample paragraph, 80 s per voice, with a table
// of errors by transition; "[.mismatch]": four sentences against each other's transcripts)
// give the figures of data/speech/transcript-alignment.json. For tuning, TRANSCRIPT_OPTIONS
// names another tunables file, and AVSPEECH_FESTIVAL_CACHE a folder that keeps festival's
// speech between runs.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <iomanip>
#include <iostream>
#include <map>
#include <random>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>
#include <samplerate.h>

#include "common/speech_engine/listen/reference_rendition.hpp"
#include "common/speech_engine/listen/transcript_aligner.hpp"
#include "tests/support/festival_speech.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using Type = EngineEvent::Type;

namespace {

constexpr int kRate = 22050;

// eSpeak NG allows one owner per process: this test's, made on first use.
EspeakLibrary& espeak() {
  static EspeakLibrary library;
  return library;
}

std::vector<std::int16_t> resampled(const std::vector<std::int16_t>& in, int from_rate) {
  std::vector<float> input(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) input[i] = static_cast<float>(in[i]) / 32768.0f;
  const double ratio = static_cast<double>(kRate) / from_rate;
  std::vector<float> output(static_cast<std::size_t>(std::ceil(static_cast<double>(in.size()) * ratio)) + 16);
  SRC_DATA data{};
  data.data_in = input.data();
  data.input_frames = static_cast<long>(input.size());
  data.data_out = output.data();
  data.output_frames = static_cast<long>(output.size());
  data.src_ratio = ratio;
  const int error = src_simple(&data, SRC_SINC_MEDIUM_QUALITY, 1);
  if (error != 0) throw std::runtime_error(src_strerror(error));
  std::vector<std::int16_t> out(static_cast<std::size_t>(data.output_frames_gen));
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<std::int16_t>(std::clamp(std::lround(output[i] * 32768.0f), -32768L, 32767L));
  return out;
}

// Festival's phones as IPA (data/visemes/arpabet-ipa.json), "" for silence.
std::string festival_ipa(const std::string& phone) {
  static const nlohmann::json table = [] {
    std::ifstream in(std::string(AVSPEECH_SOURCE_DATA_DIR) + "/visemes/arpabet-ipa.json");
    return nlohmann::json::parse(in);
  }();
  std::string upper = phone;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const auto& s : table["silence"])
    if (s.get<std::string>() == upper) return "";
  const auto& phones = table["phones"];
  if (!phones.contains(upper)) throw std::runtime_error("festival phone " + phone + " not in arpabet-ipa.json");
  return phones[upper].get<std::string>();
}

enum class PhoneClass { stop, fricative, nasal, vowel, liquid_glide, pause };
constexpr std::array<const char*, 6> kClassNames{"stops", "fricatives", "nasals", "vowels", "liquids/glides", "pauses"};
std::string name_of(PhoneClass c) { return kClassNames[static_cast<std::size_t>(c)]; }

PhoneClass class_of(const std::string& ipa) {
  if (ipa.empty()) return PhoneClass::pause;
  const auto starts = [&](std::initializer_list<const char*> prefixes) {
    return std::any_of(prefixes.begin(), prefixes.end(), [&](const char* p) { return ipa.starts_with(p); });
  };
  if (starts({"p", "b", "t", "d", "k", "ɡ", "g", "ʔ", "ɾ"})) return PhoneClass::stop;  // affricates and the flap too
  if (starts({"f", "v", "θ", "ð", "s", "z", "ʃ", "ʒ", "h"})) return PhoneClass::fricative;
  if (starts({"m", "n", "ŋ"})) return PhoneClass::nasal;
  if (starts({"l", "ɹ", "r", "w", "j"})) return PhoneClass::liquid_glide;
  return PhoneClass::vowel;
}

std::string without_length(std::string ipa) {
  for (const char* mark : {"ː", "ˈ", "ˌ"})
    for (std::size_t at; (at = ipa.find(mark)) != std::string::npos;) ipa.erase(at, std::string_view(mark).size());
  return ipa;
}

struct Phone {
  std::string ipa;
  double start_s = 0;
};

// Pairs of indices (a, b) matched by the cheapest edit of `a` into `b`: the same sound costs
// nothing, the same class a little, another class as much as leaving both out.
std::vector<std::pair<std::size_t, std::size_t>> matched(const std::vector<Phone>& a, const std::vector<Phone>& b) {
  const std::size_t n = a.size(), m = b.size();
  const auto substitution = [&](std::size_t i, std::size_t j) {
    if (without_length(a[i].ipa) == without_length(b[j].ipa)) return 0.0;
    if (class_of(a[i].ipa) == class_of(b[j].ipa)) return 0.6;
    return 2.0;
  };
  std::vector<double> cost((n + 1) * (m + 1), 0);
  const auto at = [m](std::size_t i, std::size_t j) { return i * (m + 1) + j; };
  for (std::size_t i = 0; i <= n; ++i) cost[at(i, 0)] = static_cast<double>(i);
  for (std::size_t j = 0; j <= m; ++j) cost[at(0, j)] = static_cast<double>(j);
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j)
      cost[at(i, j)] = std::min({cost[at(i - 1, j - 1)] + substitution(i - 1, j - 1), cost[at(i - 1, j)] + 1,
                                 cost[at(i, j - 1)] + 1});
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = n, j = m; i > 0 && j > 0;) {
    const double s = substitution(i - 1, j - 1);
    if (cost[at(i, j)] == cost[at(i - 1, j - 1)] + s) {
      if (s < 1) pairs.emplace_back(i - 1, j - 1);  // another class: not the same boundary
      --i, --j;
    } else if (cost[at(i, j)] == cost[at(i - 1, j)] + 1) {
      --i;
    } else {
      --j;
    }
  }
  std::reverse(pairs.begin(), pairs.end());
  return pairs;
}

struct Errors {
  std::array<std::vector<double>, 6> by_class;  // |aligned - truth| of phone starts, ms
  // aligned - truth by (class before, class of the phone), for the evaluation's table.
  std::map<std::pair<PhoneClass, PhoneClass>, std::vector<double>> signed_by_transition;
  std::vector<double> all() const {
    std::vector<double> v;
    for (const auto& c : by_class) v.insert(v.end(), c.begin(), c.end());
    return v;
  }
  void add(const Errors& other) {
    for (std::size_t c = 0; c < by_class.size(); ++c)
      by_class[c].insert(by_class[c].end(), other.by_class[c].begin(), other.by_class[c].end());
    for (const auto& [key, errors] : other.signed_by_transition)
      signed_by_transition[key].insert(signed_by_transition[key].end(), errors.begin(), errors.end());
  }
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double rank = p * static_cast<double>(v.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(rank));
  const std::size_t above = std::min(below + 1, v.size() - 1);
  return v[below] + (rank - static_cast<double>(below)) * (v[above] - v[below]);
}

std::string summary(const std::string& title, const Errors& e) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1);
  const std::vector<double> all = e.all();
  s << title << ": all n=" << all.size() << " p50 " << percentile(all, 0.5) << " p90 " << percentile(all, 0.9) << " ms";
  for (std::size_t c = 0; c < e.by_class.size(); ++c)
    s << " | " << kClassNames[c] << " n=" << e.by_class[c].size() << " " << percentile(e.by_class[c], 0.5) << "/"
      << percentile(e.by_class[c], 0.9);
  return s.str();
}

// The phone starts of `events` against festival's, matched by sequence. Starts at 0 (the
// audio's own start) say nothing and are left out.
Errors compare(const std::vector<EngineEvent>& events, const test::FestivalSpeech& truth) {
  std::vector<Phone> aligned, festival;
  for (const EngineEvent& e : events)
    if (e.type == Type::phoneme) {
      // One pause however eSpeak NG splits it, as the timeline has it.
      if (e.name.empty() && !aligned.empty() && aligned.back().ipa.empty()) continue;
      aligned.push_back({e.name, static_cast<double>(e.sample) / kRate});
    }
  for (const auto& p : truth.phones) {
    const std::string ipa = festival_ipa(p.phone);
    if (ipa.empty() && !festival.empty() && festival.back().ipa.empty()) continue;
    festival.push_back({ipa, p.start_s});
  }
  Errors errors;
  for (const auto& [f, a] : matched(festival, aligned)) {
    if (festival[f].start_s <= 0) continue;
    const double error_ms = (aligned[a].start_s - festival[f].start_s) * 1000.0;
    errors.by_class[static_cast<std::size_t>(class_of(festival[f].ipa))].push_back(std::abs(error_ms));
    errors.signed_by_transition[{class_of(festival[f - 1].ipa), class_of(festival[f].ipa)}].push_back(error_ms);
  }
  return errors;
}

TranscriptAligner::Options shipped_options() {
  if (const char* file = std::getenv("TRANSCRIPT_OPTIONS")) return TranscriptAligner::Options::load(file, kRate);
  return TranscriptAligner::Options::load(std::string(AVSPEECH_SOURCE_DATA_DIR) + "/speech/transcript-alignment.json", kRate);
}

ReferenceRendition reference_of(const std::string& text) {
  SpeechRequest request;
  request.text = text;
  return render_reference(espeak(), test::shipped_mapping(), request, shipped_options().tunables.alternate_variant);
}

struct Outcome {
  std::vector<EngineEvent> events;
  std::string contract_error;      // the first breach of PhonemeFinder's promises, if any
  SampleIndex most_unsettled = 0;  // the largest (received - settled) while the audio came
  SampleIndex look_ahead = 0;      // what the aligner says that stays within
  double mean_distance = 0, contrast = 0, disagreement = 0;
  bool mismatched = false;
  double cpu_s = 0;
};

// Feeds `audio` to an aligner in pieces of 1..max_piece samples (drawn with `seed`), taking
// the events after each and checking them; skip_to(skip_until) once skip_at samples are in.
Outcome align(const ReferenceRendition& reference, const std::vector<std::int16_t>& audio, std::uint32_t seed,
              std::size_t max_piece, const TranscriptAligner::Options& options, SampleIndex skip_at = -1,
              SampleIndex skip_until = -1) {
  Outcome o;
  const auto began = std::chrono::steady_clock::now();
  TranscriptAligner aligner(reference, options);
  std::mt19937 random(seed);
  std::uniform_int_distribution<std::size_t> piece(1, max_piece);
  SampleIndex settled = 0;
  bool skipped = false;
  const auto take = [&](SampleIndex received) {
    const std::size_t before = o.events.size();
    aligner.take(o.events);
    for (std::size_t i = before; i < o.events.size() && o.contract_error.empty(); ++i) {
      const EngineEvent& e = o.events[i];
      const std::string what = "event " + std::to_string(i) + " (\"" + e.name + "\") at " + std::to_string(e.sample);
      if (e.sample < settled) o.contract_error = what + " before settled() " + std::to_string(settled);
      if (i > 0 && e.sample < o.events[i - 1].sample) o.contract_error = what + " before the one before it";
      if (skipped && e.sample < skip_until) o.contract_error = what + " before the skip to " + std::to_string(skip_until);
    }
    const SampleIndex now = aligner.settled();
    if (now < settled && o.contract_error.empty()) o.contract_error = "settled() went back";
    settled = std::max(settled, now);
    o.most_unsettled = std::max(o.most_unsettled, received - now);
  };
  for (std::size_t at = 0; at < audio.size();) {
    const std::size_t n = std::min(piece(random), audio.size() - at);
    aligner.add(std::span(audio).subspan(at, n));
    at += n;
    if (skip_at >= 0 && !skipped && static_cast<SampleIndex>(at) >= skip_at) {
      aligner.skip_to(skip_until);
      skipped = true;
    }
    take(static_cast<SampleIndex>(at));
  }
  aligner.finish(static_cast<SampleIndex>(audio.size()));
  take(0);
  if (aligner.settled() != static_cast<SampleIndex>(audio.size()) && o.contract_error.empty())
    o.contract_error = "settled() is not the end after finish()";
  o.look_ahead = aligner.look_ahead();
  o.mean_distance = aligner.mean_distance();
  o.contrast = aligner.contrast();
  o.disagreement = aligner.disagreement();
  o.mismatched = aligner.mismatched();
  o.cpu_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return o;
}

struct Spoken {
  test::FestivalSpeech festival;
  std::vector<std::int16_t> audio;  // at kRate
};

// The folder festival writes into: this process's, removed when the binary ends.
const std::filesystem::path& work_dir() {
  struct Dir {
    std::filesystem::path path = std::filesystem::temp_directory_path() / ("avspeech_transcript_" + std::to_string(getpid()));
    ~Dir() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Dir dir;
  return dir.path;
}

Spoken speak(const std::string& voice, const std::string& text, const std::string& name) {
  Spoken s;
  const char* cache = std::getenv("AVSPEECH_FESTIVAL_CACHE");
  const std::filesystem::path cached =
      cache ? std::filesystem::path(cache) / (voice + "_" + std::to_string(std::hash<std::string>{}(text))) : std::filesystem::path();
  if (cache && std::filesystem::exists(cached)) {
    std::ifstream in(cached, std::ios::binary);
    std::size_t phones = 0, samples = 0;
    in >> phones;
    for (std::size_t i = 0; i < phones; ++i) {
      test::FestivalPhone p;
      in >> p.phone >> p.start_s >> p.end_s;
      s.festival.phones.push_back(p);
    }
    in >> samples;
    in.get();
    s.audio.resize(samples);
    in.read(reinterpret_cast<char*>(s.audio.data()), static_cast<std::streamsize>(samples * 2));
    return s;
  }
  s.festival = test::festival_say(text, voice, work_dir(), name);
  s.audio = resampled(s.festival.samples, s.festival.format.sample_rate);
  if (cache) {
    std::ofstream out(cached, std::ios::binary);
    out << s.festival.phones.size() << "\n" << std::setprecision(10);
    for (const auto& p : s.festival.phones) out << p.phone << " " << p.start_s << " " << p.end_s << "\n";
    out << s.audio.size() << "\n";
    out.write(reinterpret_cast<const char*>(s.audio.data()), static_cast<std::streamsize>(s.audio.size() * 2));
  }
  return s;
}

// Festival's speech of `text` in each voice, made once per run of this binary: the voices in
// parallel (festival's start-up is most of its time).
const std::map<std::string, Spoken>& festival_speech(const std::string& text, const std::vector<std::string>& voices) {
  static std::map<std::string, std::map<std::string, Spoken>> made;
  static int calls = 0;
  std::map<std::string, Spoken>& spoken = made[text];
  std::vector<std::pair<std::string, std::future<Spoken>>> jobs;
  for (const std::string& voice : voices)
    if (!spoken.count(voice))
      jobs.emplace_back(voice, std::async(std::launch::async, speak, voice, text, voice + std::to_string(++calls)));
  for (auto& [voice, job] : jobs) spoken.emplace(voice, job.get());
  return spoken;
}

const std::vector<std::string> kVoices{"kal", "ked", "slt"};

constexpr const char* kSentences =
    "The old lighthouse stood at the edge of the cliff, its white paint peeling in long strips. "
    "Every evening, just before sunset, the keeper climbed the spiral stairs to light the lamp.";

std::string cpu_figures(const Outcome& o, const Spoken& s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(4) << "real-time factor " << o.cpu_s / (static_cast<double>(s.audio.size()) / kRate)
      << std::setprecision(1) << ", look-ahead used " << samples_to_ms(o.most_unsettled, kRate) << " of "
      << samples_to_ms(o.look_ahead, kRate) << " ms, contrast " << std::setprecision(3) << o.contrast << ", disagreement "
      << o.disagreement;
  return out.str();
}

}  // namespace

TEST_CASE("festival's speech is aligned to eSpeak NG's rendition of its transcript, within the floors measured") {
  // Measured on these two sentences (hold 150 ms, look-ahead 244 ms), p50/p90 of the phone
  // starts: kal 8.0/48.1 ms, ked 14.9/49.9, slt 10.2/49.3 (before the woman's rendition and
  // the fixed path's pace: 8.6/48.3, 15.9/51.0, 9.2/48.5, by which the floors were set, a
  // quarter more). (The paragraph of the hidden evaluation, 2681 starts: 9.4/39.7.)
  const std::map<std::string, std::pair<double, double>> floors{
      {"kal", {13, 60}}, {"ked", {22, 64}}, {"slt", {19, 61}}};
  // (fall_fraction 0.9: closures where the sound before stops, as the benchmark's truth,
  // bench/acoustic, has them, 20-29 ms after festival's labels, which this test compares
  // with: kal 10.1/48.1, ked 17.6/49.9, slt 15.0/49.3; the p50 floors raised to a quarter
  // more.)
  const ReferenceRendition reference = reference_of(kSentences);
  const auto& spoken = festival_speech(kSentences, kVoices);
  Errors total;
  for (const std::string& voice : kVoices) {
    const Spoken& s = spoken.at(voice);
    const Outcome o = align(reference, s.audio, 1, 2000, shipped_options());
    INFO(voice << ": " << o.contract_error);
    CHECK(o.contract_error.empty());
    CHECK(o.most_unsettled <= o.look_ahead);
    CHECK_FALSE(o.mismatched);
    const Errors e = compare(o.events, s.festival);
    total.add(e);
    std::cout << summary(voice, e) << "\n  " << cpu_figures(o, s) << "\n";
    const std::vector<double> all = e.all();
    CHECK(all.size() >= 100);  // the phone strings matched
    CHECK(percentile(all, 0.5) <= floors.at(voice).first);
    CHECK(percentile(all, 0.9) <= floors.at(voice).second);
  }
  std::cout << summary("all voices", total) << "\n";
}

TEST_CASE("pieces of any size give the same events, and a quieter recording much the same") {
  const ReferenceRendition reference = reference_of(kSentences);
  const Spoken& s = festival_speech(kSentences, kVoices).at("kal");
  const auto options = shipped_options();
  const Outcome whole = align(reference, s.audio, 1, s.audio.size(), options);
  REQUIRE(whole.contract_error.empty());
  for (const auto& [seed, most] : std::vector<std::pair<std::uint32_t, std::size_t>>{{2, 7}, {4, 5000}}) {
    const Outcome pieces = align(reference, s.audio, seed, most, options);
    INFO("pieces of up to " << most << " samples");
    REQUIRE(pieces.contract_error.empty());
    REQUIRE(pieces.events.size() == whole.events.size());
    for (std::size_t i = 0; i < whole.events.size(); ++i) {
      INFO("event " << i);
      CHECK(pieces.events[i].type == whole.events[i].type);
      CHECK(pieces.events[i].sample == whole.events[i].sample);
      CHECK(pieces.events[i].closure == whole.events[i].closure);
      CHECK(pieces.events[i].name == whole.events[i].name);
      CHECK(pieces.events[i].text_position == whole.events[i].text_position);
    }
  }
  // 20 dB down: the features' floor and levels are relative to the loudest, so the errors
  // stay near the loud recording's.
  std::vector<std::int16_t> quiet(s.audio.size());
  for (std::size_t i = 0; i < quiet.size(); ++i) quiet[i] = static_cast<std::int16_t>(s.audio[i] / 10);
  const Errors loud_errors = compare(whole.events, s.festival);
  const Errors quiet_errors = compare(align(reference, quiet, 1, 2000, options).events, s.festival);
  CHECK(percentile(quiet_errors.all(), 0.5) <= percentile(loud_errors.all(), 0.5) + 3);
  // (15 ms: until its first syllable a much quieter recording is judged by a loudest taken 12 dB
  // under the reference's, so that a recording's noisy leading silence counts as silence:
  // data/speech/transcript-alignment.json, loudest_prior_below_db.)
  CHECK(percentile(quiet_errors.all(), 0.9) <= percentile(loud_errors.all(), 0.9) + 15);
}

TEST_CASE("words and sentences come with their first phoneme, phonemes are apart, stops keep a closure") {
  const ReferenceRendition reference = reference_of(kSentences);
  const Spoken& s = festival_speech(kSentences, kVoices).at("ked");
  const Outcome o = align(reference, s.audio, 5, 2000, shipped_options());
  REQUIRE(o.contract_error.empty());
  std::size_t words = 0, stops_with_closure = 0;
  SampleIndex last_phoneme = -1;
  for (std::size_t i = 0; i < o.events.size(); ++i) {
    const EngineEvent& e = o.events[i];
    if (e.type == Type::word && e.length > 0) {
      ++words;
      // The next phoneme (after any other points) sits at the word's sample.
      auto next = std::find_if(o.events.begin() + static_cast<std::ptrdiff_t>(i), o.events.end(),
                               [](const EngineEvent& x) { return x.type == Type::phoneme; });
      REQUIRE(next != o.events.end());
      CHECK(next->sample >= e.sample);
    }
    if (e.type != Type::phoneme) continue;
    INFO("phoneme " << i << " \"" << e.name << "\" at " << e.sample);
    CHECK(e.sample > last_phoneme);  // 0 ms phonemes would vanish from the timeline
    last_phoneme = e.sample;
    if (e.closure > 0) ++stops_with_closure;
  }
  CHECK(words >= 30);
  CHECK(stops_with_closure >= 15);
  // Festival pauses after "lighthouse" where eSpeak NG does not: an optional pause taken.
  const std::size_t pauses = static_cast<std::size_t>(
      std::count_if(o.events.begin(), o.events.end(), [](const EngineEvent& e) { return e.type == Type::phoneme && e.name.empty(); }));
  const std::size_t reference_pauses = static_cast<std::size_t>(std::count_if(
      reference.events.begin(), reference.events.end(), [](const EngineEvent& e) { return e.type == Type::phoneme && e.name.empty(); }));
  CHECK(pauses > reference_pauses);
}

TEST_CASE("skip_to: nothing before the skip, then the alignment goes on as before") {
  const ReferenceRendition reference = reference_of(kSentences);
  const Spoken& s = festival_speech(kSentences, kVoices).at("slt");
  const auto options = shipped_options();
  const Outcome plain = align(reference, s.audio, 6, 2000, options);
  // At 2 s the caller gives up on what is unsettled and fills up to 2.5 s itself.
  const SampleIndex skip_at = 2 * kRate, until = 5 * kRate / 2;
  const Outcome skipped = align(reference, s.audio, 6, 2000, options, skip_at, until);
  INFO(skipped.contract_error);
  REQUIRE(skipped.contract_error.empty());
  // The events from the skip on are those of the plain run after it, the phoneme sounding at
  // the skip's end first.
  std::vector<EngineEvent> after;
  const EngineEvent* sounding = nullptr;
  for (const EngineEvent& e : plain.events) {
    if (e.sample >= until) after.push_back(e);
    else if (e.type == Type::phoneme) sounding = &e;
  }
  REQUIRE(sounding);
  std::vector<EngineEvent> late;
  for (const EngineEvent& e : skipped.events)
    if (e.sample >= until) late.push_back(e);
  REQUIRE(late.size() == after.size() + 1);
  CHECK(late.front().sample == until);
  CHECK(late.front().name == sounding->name);
  for (std::size_t i = 0; i < after.size(); ++i) {
    CHECK(late[i + 1].sample == after[i].sample);
    CHECK(late[i + 1].name == after[i].name);
  }
}

TEST_CASE("a transcript that is not what is spoken is flagged") {
  // Measured (the hidden [.mismatch] case, 12 matching and 36 mismatched sentence pairs, three
  // voices): matching contrast 1.27-1.37 and disagreement 0.01-0.16; 35 of the 36 mismatched
  // pairs above 1.42 or 0.25. These two are among them.
  const Spoken& s = festival_speech(kSentences, kVoices).at("kal");
  const auto options = shipped_options();
  const Outcome right = align(reference_of(kSentences), s.audio, 1, 2000, options);
  CHECK_FALSE(right.mismatched);
  const Outcome wrong = align(reference_of("Ships passing in the night relied on that steady beam to find their way past "
                                           "the rocks. Nobody in the village could remember a time when the light had failed."),
                              s.audio, 1, 2000, options);
  INFO("right: contrast " << right.contrast << ", disagreement " << right.disagreement << "; wrong: contrast "
                          << wrong.contrast << ", disagreement " << wrong.disagreement);
  CHECK(wrong.mismatched);
  CHECK(wrong.contrast > right.contrast);
}

TEST_CASE("the tunables file is checked") {
  const std::filesystem::path file = work_dir() / "tunables.json";
  std::filesystem::create_directories(work_dir());
  nlohmann::json json = nlohmann::json::parse(std::ifstream(std::string(AVSPEECH_SOURCE_DATA_DIR) + "/speech/transcript-alignment.json"));
  json.erase("hop_ms");
  std::ofstream(file) << json.dump();
  CHECK_THROWS_WITH(TranscriptAligner::Options::load(file, kRate), Catch::Contains("hop_ms") && Catch::Contains("missing"));
  json["hop_ms"] = 500;
  std::ofstream(file) << json.dump();
  CHECK_THROWS_WITH(TranscriptAligner::Options::load(file, kRate), Catch::Contains("hop_ms"));
  json["hop_ms"] = 5;
  json["hop_mz"] = 5;
  std::ofstream(file) << json.dump();
  CHECK_THROWS_WITH(TranscriptAligner::Options::load(file, kRate), Catch::Contains("hop_mz"));
  // Options{}: the shipped file's.
  const ReferenceRendition reference = reference_of("Hello.");
  CHECK(TranscriptAligner(reference, {}).look_ahead() == TranscriptAligner(reference, shipped_options()).look_ahead());
}

TEST_CASE("evaluation on the sample paragraph", "[.evaluation]") {
  const ReferenceRendition reference = reference_of(test::kParagraph);
  const auto& spoken = festival_speech(test::kParagraph, kVoices);
  Errors total;
  for (const std::string& voice : kVoices) {
    const Spoken& s = spoken.at(voice);
    const Outcome o = align(reference, s.audio, 1, 2000, shipped_options());
    CHECK(o.contract_error.empty());
    const Errors e = compare(o.events, s.festival);
    total.add(e);
    std::cout << summary(voice, e) << "\n  " << cpu_figures(o, s) << "\n";
  }
  std::cout << summary("all voices", total) << "\nby transition (aligned - festival, ms):\n";
  std::vector<std::pair<std::pair<PhoneClass, PhoneClass>, std::vector<double>>> rows(total.signed_by_transition.begin(),
                                                                                      total.signed_by_transition.end());
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.second.size() > b.second.size(); });
  for (const auto& [key, errors] : rows) {
    std::vector<double> absolute;
    for (double x : errors) absolute.push_back(std::abs(x));
    std::cout << std::fixed << std::setprecision(1) << "  " << name_of(key.first) << " -> " << name_of(key.second)
              << ": n=" << errors.size() << " median " << percentile(errors, 0.5) << ", |error| p50 "
              << percentile(absolute, 0.5) << " p90 " << percentile(absolute, 0.9) << "\n";
  }
}

TEST_CASE("mismatch figures", "[.mismatch]") {
  const std::vector<std::string> texts = {
      "The old lighthouse stood at the edge of the cliff, its white paint peeling in long strips.",
      "Every evening, just before sunset, the keeper climbed the spiral stairs to light the lamp.",
      "Ships passing in the night relied on that steady beam to find their way past the rocks.",
      "Nobody in the village could remember a time when the light had failed."};
  for (std::size_t a = 0; a < texts.size(); ++a) {
    const auto& spoken = festival_speech(texts[a], kVoices);
    for (const std::string& voice : kVoices)
      for (std::size_t b = 0; b < texts.size(); ++b) {
        const Outcome o = align(reference_of(texts[b]), spoken.at(voice).audio, 1, 2000, shipped_options());
        std::cout << voice << " audio " << a << " transcript " << b << (a == b ? " (matching)" : "") << ": contrast "
                  << o.contrast << ", disagreement " << o.disagreement << (o.mismatched ? ", mismatched" : "") << "\n";
      }
  }
}
