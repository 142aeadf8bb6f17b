#include "common/speech_engine/listen/transcript_aligner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/data_files.hpp"
#include "common/json_fields.hpp"
#include "common/speech_engine/listen/mfcc_features.hpp"
#include "common/speech_engine/listen/online_dtw.hpp"
#include "common/speech_engine/listen/pitch_vote.hpp"

namespace avspeech {
// (A named namespace: the listen library is built in unity batches, where anonymous
// namespaces of different files meet.)
namespace transcript_alignment {

using Tunables = TranscriptAlignmentTunables;

struct NumberKey {
  const char* name;
  double Tunables::*member;  // none: hold_ms, which is Options::hold
  double low, high;
};
constexpr std::array<NumberKey, 38> kNumberKeys{{
    {"hold_ms", nullptr, 0, 5000},
    {"window_ms", &Tunables::window_ms, 5, 100},
    {"hop_ms", &Tunables::hop_ms, 1, 50},
    {"low_hz", &Tunables::low_hz, 0, 4000},
    {"high_hz", &Tunables::high_hz, 500, 24000},
    {"floor_below_loudest_db", &Tunables::floor_below_loudest_db, 10, 150},
    {"min_floor_db", &Tunables::min_floor_db, -200, -20},
    {"cepstrum_weight", &Tunables::cepstrum_weight, 0, 100},
    {"delta_weight", &Tunables::delta_weight, 0, 100},
    {"level_delta_weight", &Tunables::level_delta_weight, 0, 100},
    {"level_weight", &Tunables::level_weight, 0, 100},
    {"level_range_db", &Tunables::level_range_db, 1, 150},
    {"silence_db", &Tunables::silence_db, 1, 150},
    {"loudest_prior_below_db", &Tunables::loudest_prior_below_db, 0, 150},
    {"speech_level_db", &Tunables::speech_level_db, 1, 150},
    {"mean_prior_frames", &Tunables::mean_prior_frames, 0, 100000},
    {"variance_normalisation", &Tunables::variance_normalisation, 0, 1},
    {"reach_ms", &Tunables::reach_ms, 50, 10000},
    {"hold_cost", &Tunables::hold_cost, 0, 1000},
    {"skip_cost", &Tunables::skip_cost, 0, 1000},
    {"optional_pause_min_ms", &Tunables::optional_pause_min_ms, 0, 2000},
    {"refine_ms", &Tunables::refine_ms, 0, 200},
    {"landmark_span_ms", &Tunables::landmark_span_ms, 1, 100},
    {"landmark_min_db", &Tunables::landmark_min_db, 0, 100},
    {"landmark_fraction", &Tunables::landmark_fraction, 0, 0.5},
    {"fall_fraction", &Tunables::fall_fraction, 0, 1},
    {"landmark_distance_db_per_ms", &Tunables::landmark_distance_db_per_ms, 0, 100},
    {"pause_floor_ms", &Tunables::pause_floor_ms, 0, 1000},
    {"approach_fraction", &Tunables::approach_fraction, 0, 1},
    {"midpoint_ms", &Tunables::midpoint_ms, 1, 200},
    {"pause_margin_db", &Tunables::pause_margin_db, 0, 100},
    {"min_phoneme_ms", &Tunables::min_phoneme_ms, 0, 100},
    {"release_wait_ms", &Tunables::release_wait_ms, 0, 2000},
    {"mismatch_contrast", &Tunables::mismatch_contrast, 1, 10},
    {"mismatch_disagreement", &Tunables::mismatch_disagreement, 0, 1},
    {"mismatch_min_ms", &Tunables::mismatch_min_ms, 0, 60000},
    {"alternate_above_hz", &Tunables::alternate_above_hz, 0, 1000},
    {"alternate_voiced_ms", &Tunables::alternate_voiced_ms, 10, 10000},
}};
struct CountKey {
  const char* name;
  int Tunables::*member;
  int low, high;
};
constexpr std::array<CountKey, 4> kCountKeys{{
    {"filters", &Tunables::filters, 4, 128},
    {"coefficients", &Tunables::coefficients, 2, 64},
    {"delta_frames", &Tunables::delta_frames, 1, 10},
    {"max_rows_per_column", &Tunables::max_rows_per_column, 1, 10},
}};

MfccSettings mfcc_settings(const Tunables& t, int sample_rate) {
  MfccSettings s;
  s.sample_rate = sample_rate;
  s.window = static_cast<int>(ms_to_samples(t.window_ms, sample_rate));
  s.hop = static_cast<int>(ms_to_samples(t.hop_ms, sample_rate));
  s.filters = t.filters;
  s.coefficients = t.coefficients;
  s.low_hz = t.low_hz;
  s.high_hz = std::min(t.high_hz, sample_rate / 2.0);
  s.floor_below_loudest_db = t.floor_below_loudest_db;
  s.min_floor_db = t.min_floor_db;
  return s;
}

// How one side's cepstra are normalised: less their mean over speech, times a scale (the
// reference's spread over the side's own, with variance normalisation; else 1).
struct Normalisation {
  std::vector<double> mean, scale;
};

// Means and variances of cepstra over speech frames, counted from a prior (the reference's,
// worth prior_frames frames) while the incoming speech is still short.
class CepstralStatistics {
 public:
  CepstralStatistics(std::size_t coefficients, double prior_frames)
      : sum_(coefficients, 0.0), squares_(coefficients, 0.0), prior_(prior_frames) {}
  void add(std::span<const float> cepstra) {
    for (std::size_t c = 0; c < sum_.size(); ++c) {
      sum_[c] += cepstra[c];
      squares_[c] += double{cepstra[c]} * cepstra[c];
    }
    ++count_;
  }
  // Against `prior` (prior_frames of it), with variance normalisation toward `reference_variance`.
  void normalisation(const Normalisation& prior, const std::vector<double>& reference_variance, bool variance,
                     Normalisation& out) const {
    const double weight = prior_ + static_cast<double>(count_);
    out.mean.resize(sum_.size());
    out.scale.assign(sum_.size(), 1.0);
    for (std::size_t c = 0; c < sum_.size(); ++c) {
      if (weight <= 0) {
        out.mean[c] = prior.mean[c];
        continue;
      }
      const double mean = (prior_ * prior.mean[c] + sum_[c]) / weight;
      out.mean[c] = mean;
      if (!variance) continue;
      const double prior_square = reference_variance[c] + prior.mean[c] * prior.mean[c];
      const double var = (prior_ * prior_square + squares_[c]) / weight - mean * mean;
      if (var > 1e-9) out.scale[c] = std::sqrt(reference_variance[c] / var);
    }
  }
  std::size_t count() const { return count_; }
  std::vector<double> mean() const {
    std::vector<double> m(sum_.size());
    for (std::size_t c = 0; c < m.size(); ++c) m[c] = count_ ? sum_[c] / static_cast<double>(count_) : 0.0;
    return m;
  }
  std::vector<double> variance() const {
    std::vector<double> v(sum_.size());
    const std::vector<double> m = mean();
    for (std::size_t c = 0; c < v.size(); ++c) v[c] = count_ ? squares_[c] / static_cast<double>(count_) - m[c] * m[c] : 1.0;
    return v;
  }

 private:
  std::vector<double> sum_, squares_;
  double prior_;
  std::size_t count_ = 0;
};

// The feature vectors the warp compares, made from MFCC frames: c1.. less their speech mean,
// their deltas, the level's delta, and the level below the loudest (clipped at the range).
// Frame t's vector needs frames up to t + delta_frames.
class FeatureMaker {
 public:
  FeatureMaker(const Tunables& t, std::size_t coefficients) : t_(t), coefficients_(coefficients) {
    for (int k = 1; k <= t.delta_frames; ++k) delta_norm_ += 2.0 * k * k;
  }
  std::size_t dimension() const { return 2 * (coefficients_ - 1) + 2; }

  float relative_level(float level, float loudest) const {
    return std::clamp(level - loudest, static_cast<float>(-t_.level_range_db), 0.0f);
  }

  // Frame t of `mfcc` with the given cepstral mean and loudest level.
  void make(const MfccFeatures& mfcc, std::size_t t, const Normalisation& normal, float loudest,
            std::vector<float>& out) const {
    const std::vector<double>& mean = normal.mean;
    const std::vector<double>& scale = normal.scale;
    const auto last = static_cast<std::ptrdiff_t>(mfcc.frames()) - 1;
    const auto kept = static_cast<std::ptrdiff_t>(mfcc.first_kept());
    const auto at = [&](std::ptrdiff_t k) { return static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(k, kept, last)); };
    const auto frame = static_cast<std::ptrdiff_t>(t);
    const std::span<const float> c = mfcc.cepstra(t);
    for (std::size_t k = 1; k < coefficients_; ++k)
      out.push_back(static_cast<float>(t_.cepstrum_weight * (c[k] - mean[k]) * scale[k]));
    for (std::size_t k = 1; k < coefficients_; ++k) {
      double sum = 0;
      for (int d = 1; d <= t_.delta_frames; ++d) sum += d * (mfcc.cepstra(at(frame + d))[k] - mfcc.cepstra(at(frame - d))[k]);
      out.push_back(static_cast<float>(t_.delta_weight * sum * scale[k] / delta_norm_));
    }
    double level_sum = 0;
    for (int d = 1; d <= t_.delta_frames; ++d)
      level_sum += d * (relative_level(mfcc.level_db(at(frame + d)), loudest) -
                        relative_level(mfcc.level_db(at(frame - d)), loudest));
    out.push_back(static_cast<float>(t_.level_delta_weight * level_sum / delta_norm_ / t_.level_range_db));
    out.push_back(static_cast<float>(t_.level_weight * relative_level(mfcc.level_db(t), loudest) / t_.level_range_db));
  }

  // A frame of steady silence: the spectrum's floor, no change.
  void make_silence(std::span<const float> floor_cepstra, const Normalisation& normal, std::vector<float>& out) const {
    for (std::size_t k = 1; k < coefficients_; ++k)
      out.push_back(static_cast<float>(t_.cepstrum_weight * (floor_cepstra[k] - normal.mean[k]) * normal.scale[k]));
    for (std::size_t k = 1; k < coefficients_; ++k) out.push_back(0.0f);
    out.push_back(0.0f);
    out.push_back(static_cast<float>(-t_.level_weight));
  }

 private:
  const Tunables& t_;
  std::size_t coefficients_;
  double delta_norm_ = 0;
};

// The classes of sound whose boundaries are refined alike (by the IPA's first letter, as
// eSpeak NG's English writes them).
enum class Sound { pause, stop, fricative, nasal, liquid, vowel };

Sound sound_of(const std::string& ipa) {
  if (ipa.empty()) return Sound::pause;
  const auto starts = [&](std::initializer_list<const char*> prefixes) {
    return std::any_of(prefixes.begin(), prefixes.end(), [&](const char* p) { return ipa.starts_with(p); });
  };
  if (starts({"p", "b", "t", "d", "k", "ɡ", "g", "ʔ", "c", "q", "ɟ"})) return Sound::stop;  // affricates too
  if (starts({"f", "v", "θ", "ð", "s", "z", "ʃ", "ʒ", "h", "x", "ç", "ɣ", "χ", "ɸ", "β"})) return Sound::fricative;
  if (starts({"m", "n", "ŋ", "ɲ", "ɴ"})) return Sound::nasal;
  if (starts({"l", "ɹ", "r", "w", "j", "ɾ", "ʎ", "ɫ", "ɻ", "ʋ"})) return Sound::liquid;
  return Sound::vowel;
}

// What a boundary's landmark is: which level changes there, and how.
enum class Band { whole, low };  // the pre-emphasized level; the level below ~800 Hz (voicing)
enum class Change {
  none,
  rise, fall,      // the steepest rise (fall) of the band's level
  onset, offset,   // where the level first rises above (last falls to) a pause's floor
  midpoint,        // where the spectrum is as near the sound after as the sound before
  approach,        // where the spectrum starts moving toward the sound after
};
struct Landmark {
  Change change = Change::none;
  Band band = Band::whole;
};

Landmark landmark_between(Sound before, Sound after) {
  if (after == Sound::pause) return before == Sound::pause ? Landmark{} : Landmark{Change::offset};
  // (A stop after a pause starts with its closure, as silent as the pause: no landmark.)
  if (before == Sound::pause) return after == Sound::stop ? Landmark{} : Landmark{Change::onset};
  switch (after) {
    case Sound::stop:
      return {Change::fall};  // the closure
    case Sound::fricative:
      if (before == Sound::stop) return {Change::rise};  // the release
      return {Change::fall};  // the voicing's formants end (a tilt toward the hiss came ~17 ms late)
    case Sound::nasal:
      return before == Sound::vowel || before == Sound::liquid ? Landmark{Change::fall} : Landmark{};
    case Sound::vowel:
    case Sound::liquid:
      if (before == Sound::stop || before == Sound::fricative) return {Change::rise, Band::low};  // voicing's onset
      if (before == Sound::nasal) return {Change::rise};                                         // out of the murmur
      if (after == Sound::liquid && before == Sound::vowel) return {Change::approach};
      return {Change::midpoint};  // vowels and glides move into each other
    case Sound::pause: break;
  }
  return {};
}

// One entry of what is handed out: a reference event, or an optional pause between two words
// (its reference row: the warp's dwell there says whether the incoming speaker paused).
struct Item {
  EngineEvent event;
  bool optional_pause = false;
  int row = -1;
  bool phoneme() const { return optional_pause || event.type == EngineEvent::Type::phoneme; }
};

// The incoming samples from some point on, and level contours over spans of them.
class IncomingAudio {
 public:
  void append(std::span<const std::int16_t> samples) { samples_.insert(samples_.end(), samples.begin(), samples.end()); }
  SampleIndex end() const { return base_ + static_cast<SampleIndex>(samples_.size()); }
  void forget_before(SampleIndex sample) {
    const SampleIndex drop = std::clamp<SampleIndex>(sample - base_, 0, static_cast<SampleIndex>(samples_.size()));
    samples_.erase(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(drop));
    base_ += drop;
  }
  std::int16_t at(SampleIndex i) const {
    return i < base_ || i >= end() ? std::int16_t{0} : samples_[static_cast<std::size_t>(i - base_)];
  }

  // The level (dB) of `band` in [from, from + span) for from in [first, last], each `step`.
  std::vector<double> levels(Band band, SampleIndex first, SampleIndex last, SampleIndex span, SampleIndex step,
                             int sample_rate) const {
    // Low band: two one-pole low-passes at 800 Hz, started 10 ms early to settle. Whole: a
    // first-order pre-emphasis (the formants' level, not the voicing's).
    const double a = 1.0 - std::exp(-2.0 * std::numbers::pi * 800.0 / sample_rate);
    const SampleIndex begin = band == Band::low ? first - sample_rate / 100 : first, stop = last + span;
    std::vector<double> energy(1, 0.0);  // running sums of the band's squares from `first`
    energy.reserve(static_cast<std::size_t>(stop - first) + 2);
    double y1 = 0, y2 = 0;
    for (SampleIndex i = begin; i < stop; ++i) {
      const double x = at(i);
      double y = 0;
      if (band == Band::low) {
        y1 += a * (x - y1);
        y2 += a * (y1 - y2);
        y = y2;
      } else {
        y = x - 0.95 * at(i - 1);
      }
      if (i >= first) energy.push_back(energy.back() + y * y);
    }
    std::vector<double> out;
    const double n = static_cast<double>(span);
    for (SampleIndex s = first; s <= last; s += step) {
      const auto i = static_cast<std::size_t>(s - first), j = static_cast<std::size_t>(s - first + span);
      out.push_back(10 * std::log10((energy[j] - energy[i]) / n + 1.0));  // (+1: digital silence is 0 dB)
    }
    return out;
  }

 private:
  std::vector<std::int16_t> samples_;
  SampleIndex base_ = 0;
};

}  // namespace transcript_alignment

TranscriptAligner::Options TranscriptAligner::Options::load(const std::filesystem::path& file, int sample_rate) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file.string() + ": cannot be read");
  const JsonFields fields(file.string());
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(file.string() + ": not JSON (" + e.what() + ")");
  }
  if (!json.is_object()) throw std::invalid_argument(file.string() + ": not a JSON object");
  Options options;
  std::set<std::string> given;
  for (const auto& item : json.items()) {
    const std::string& key = item.key();
    if (key == "note" || key == "why") continue;
    if (key == "alternate_variant") {
      options.tunables.alternate_variant = fields.text(item.value(), key);
      given.insert(key);
      continue;
    }
    const auto& counts = transcript_alignment::kCountKeys;
    const auto& numbers = transcript_alignment::kNumberKeys;
    const auto named = [&](const auto& k) { return key == k.name; };
    if (const auto c = std::find_if(counts.begin(), counts.end(), named); c != counts.end()) {
      options.tunables.*(c->member) = fields.count<int>(item.value(), key, c->low, c->high);
    } else if (const auto n = std::find_if(numbers.begin(), numbers.end(), named); n != numbers.end()) {
      const double v = fields.number(item.value(), key, n->low, n->high);
      if (n->member) options.tunables.*(n->member) = v;
      else options.hold = ms_to_samples(v, sample_rate);
    } else {
      fields.bad(key, "not a transcript alignment setting");
    }
    given.insert(key);
  }
  for (const transcript_alignment::NumberKey& k : transcript_alignment::kNumberKeys)
    if (!given.count(k.name)) fields.bad(k.name, "missing");
  for (const transcript_alignment::CountKey& k : transcript_alignment::kCountKeys)
    if (!given.count(k.name)) fields.bad(k.name, "missing");
  if (!given.count("alternate_variant")) fields.bad("alternate_variant", "missing");
  const TranscriptAlignmentTunables& t = options.tunables;
  if (t.coefficients > t.filters) fields.bad("coefficients", "more than filters");
  if (t.low_hz >= t.high_hz) fields.bad("high_hz", "must be above low_hz");
  if (t.window_ms < t.hop_ms) fields.bad("window_ms", "shorter than a hop");
  return options;
}

namespace transcript_alignment {
// Options{}: the shipped tunables.
TranscriptAligner::Options given_or_shipped(TranscriptAligner::Options options, int sample_rate) {
  if (options.tunables.window_ms > 0) return options;
  return TranscriptAligner::Options::load(find_data_file("speech/transcript-alignment.json"), sample_rate);
}

}  // namespace transcript_alignment

struct TranscriptAligner::State {
  using Band = transcript_alignment::Band;
  using FeatureMaker = transcript_alignment::FeatureMaker;
  using IncomingAudio = transcript_alignment::IncomingAudio;
  using Item = transcript_alignment::Item;
  using Landmark = transcript_alignment::Landmark;
  using Sound = transcript_alignment::Sound;
  using Tunables = TranscriptAlignmentTunables;
  static Landmark landmark_between(Sound before, Sound after) { return transcript_alignment::landmark_between(before, after); }
  static Sound sound_of(const std::string& ipa) { return transcript_alignment::sound_of(ipa); }

  State(ReferenceRendition r, Options o)
      : reference(std::move(r)),
        options(transcript_alignment::given_or_shipped(std::move(o), reference.sample_rate)),
        t(options.tunables),
        rate(reference.sample_rate),
        settings(transcript_alignment::mfcc_settings(t, rate)),
        maker(t, static_cast<std::size_t>(t.coefficients)),
        incoming(settings),
        refine(ms_to_samples(t.refine_ms, rate)),
        min_gap(std::max<SampleIndex>(1, ms_to_samples(t.min_phoneme_ms, rate))) {
    std::vector<bool> pause_rows;
    std::vector<float> features = reference_rows(pause_rows);
    OnlineDtw::Options warp;
    const double hop_ms = samples_to_ms(settings.hop, rate);
    warp.hold = static_cast<int>(std::ceil(samples_to_ms(options.hold, rate) / hop_ms));
    warp.reach = std::max(1, static_cast<int>(std::lround(t.reach_ms / hop_ms)));
    warp.max_rows_per_column = t.max_rows_per_column;
    warp.hold_cost = static_cast<float>(t.hold_cost);
    warp.skip_cost = static_cast<float>(t.skip_cost);
    if (!alternate.empty()) pitch_vote.emplace(rate, t.alternate_voiced_ms);
    dtw.emplace(std::move(features), std::move(pause_rows), maker.dimension(), warp, std::move(alternate));
    first_column.assign(row_time.size(), -1);
    last_column.assign(row_time.size(), -1);
    incoming_normal = reference_normal;
    incoming_statistics.emplace(reference_normal.mean.size(), t.mean_prior_frames);
    // The incoming loudness is unknown: until its speech is heard, its loudest is taken as the
    // reference's less loudest_prior_below_db (a quiet recording is not heard as all silence).
    incoming_loudest = reference_loudest - static_cast<float>(t.loudest_prior_below_db);
    // The spectrum's floor too: else a recording's leading noise, with nothing louder heard yet,
    // showed in every detail under a floor 40 dB below itself, unlike the reference's flat
    // floor in its pause rows, and the first words' rows matched it better than the pause.
    incoming.assume_loudest(incoming_loudest);
  }

  bool is_silent(float level, float loudest) const { return level < loudest - t.silence_db; }

  // A rendition's features into `mfcc`, its loudest frame and the statistics of its speech
  // frames (those within speech_level_db of the loudest), for either rendition alike.
  struct RenditionLevels {
    float loudest;
    transcript_alignment::CepstralStatistics speech;
  };
  RenditionLevels measure_rendition(MfccFeatures& mfcc, const std::vector<std::int16_t>& rendition) const {
    mfcc.add(rendition);
    // The last frames' windows and deltas see the end: the incoming audio's do too, once ended.
    mfcc.add(std::vector<std::int16_t>(static_cast<std::size_t>(settings.window), 0));
    float loudest = -std::numeric_limits<float>::infinity();
    for (std::size_t k = 0; k < mfcc.frames(); ++k) loudest = std::max(loudest, mfcc.level_db(k));
    transcript_alignment::CepstralStatistics statistics(static_cast<std::size_t>(t.coefficients), 0);
    for (std::size_t k = 0; k < mfcc.frames(); ++k)
      if (mfcc.level_db(k) >= loudest - t.speech_level_db) statistics.add(mfcc.cepstra(k));
    return {loudest, statistics};
  }

  // The reference's rows (its frames, and an optional pause at each word boundary it runs
  // through), their times, and which are pauses. Also makes the plan of items to hand out.
  std::vector<float> reference_rows(std::vector<bool>& pause_rows) {
    MfccFeatures mfcc(settings);
    const auto [loudest, statistics] = measure_rendition(mfcc, reference.audio);
    const auto n = static_cast<std::size_t>(t.coefficients);
    reference_loudest = loudest;
    reference_normal.mean = statistics.mean();
    reference_normal.scale.assign(n, 1.0);
    reference_variance = statistics.variance();

    // The spans the reference pauses over: before its first sound, at each pause, after its last.
    std::vector<std::pair<SampleIndex, SampleIndex>> pauses;
    std::vector<SampleIndex> optional;  // boundaries where an optional pause goes
    bool leading_optional = false;      // the first of them is before the first sound
    {
      SampleIndex pause_from = 0;
      bool in_pause = true, sounded = false, word_pending = false;
      for (const EngineEvent& e : reference.events) {
        if (e.type == EngineEvent::Type::word && e.length > 0) word_pending = true;
        if (e.type != EngineEvent::Type::phoneme) continue;
        if (e.name.empty()) {
          if (!in_pause) pause_from = e.sample;
          in_pause = true;
          continue;
        }
        if (in_pause) pauses.emplace_back(pause_from, e.sample);
        // Before the first sound too: eSpeak NG's rendition sounds at once, where a recording or
        // another synthesizer may start with silence (festival: 220 ms), which the first
        // phoneme would otherwise be stretched over.
        if (!sounded) leading_optional = true;
        if (!sounded || (!in_pause && word_pending)) optional.push_back(e.sample);
        in_pause = false;
        sounded = true;
        word_pending = false;
      }
      if (in_pause) pauses.emplace_back(pause_from, std::numeric_limits<SampleIndex>::max());
    }
    const auto in_pause = [&](SampleIndex s) {
      return std::any_of(pauses.begin(), pauses.end(), [&](const auto& p) { return s >= p.first && s < p.second; });
    };

    // The plan: the reference's events, an optional pause before each word that starts at a
    // boundary in `optional` (before the points at its phoneme's sample).
    std::vector<float> features;
    std::vector<float> silence;
    {
      MfccFeatures quiet(settings);
      quiet.add(std::vector<std::int16_t>(static_cast<std::size_t>(2 * settings.window), 0));
      maker.make_silence(quiet.cepstra(quiet.frames() - 1), reference_normal, silence);
    }
    std::size_t next_optional = 0;
    if (leading_optional) {
      // The first row, before every frame (at time 0), so the path may start in it.
      optional_rows.push_back(0);
      row_time.push_back(0.0);
      pause_rows.push_back(true);
      features.insert(features.end(), silence.begin(), silence.end());
      next_optional = 1;
    }
    const auto insert_optional_rows = [&](SampleIndex before) {
      // Optional pauses whose boundary lies at or before `before`.
      while (next_optional < optional.size() && optional[next_optional] <= before) {
        optional_rows.push_back(static_cast<int>(row_time.size()));
        row_time.push_back(static_cast<double>(optional[next_optional]));
        pause_rows.push_back(true);
        features.insert(features.end(), silence.begin(), silence.end());
        ++next_optional;
      }
    };
    for (std::size_t k = 0; k < mfcc.frames(); ++k) {
      insert_optional_rows(mfcc.centre(k));
      row_time.push_back(static_cast<double>(mfcc.centre(k)));
      pause_rows.push_back(is_silent(mfcc.level_db(k), loudest) && in_pause(mfcc.centre(k)));
      maker.make(mfcc, k, reference_normal, loudest, features);
    }
    insert_optional_rows(std::numeric_limits<SampleIndex>::max());
    alternate_rows(silence, pause_rows.size());

    std::size_t optional_index = 0;
    for (std::size_t i = 0; i < reference.events.size(); ++i) {
      const EngineEvent& e = reference.events[i];
      // The optional pause goes before the first of the events that belong to its phoneme.
      if (optional_index < optional.size()) {
        std::size_t anchor = i;
        while (anchor < reference.events.size() && reference.events[anchor].type != EngineEvent::Type::phoneme) ++anchor;
        if (anchor < reference.events.size() && reference.events[anchor].sample == optional[optional_index]) {
          Item pause;
          pause.event.type = EngineEvent::Type::phoneme;
          pause.optional_pause = true;
          pause.row = optional_rows[optional_index];
          plan.push_back(pause);
          ++optional_index;
        }
      }
      plan.push_back({e});
    }
    return features;
  }

  // The second rendition's features, one per reference row: each row's time mapped onto it
  // piecewise linearly between the two renditions' phoneme starts (the same phonemes), its
  // cepstra less its own speech mean and scaled to the first rendition's spread, so that both
  // are compared with the incoming frames normalised alike. None if the phonemes differ.
  void alternate_rows(const std::vector<float>& silence, std::size_t rows) {
    if (reference.alternate_audio.empty()) return;
    std::vector<std::pair<double, double>> anchors{{0.0, 0.0}};
    {
      std::vector<const EngineEvent*> a, b;
      for (const EngineEvent& e : reference.events)
        if (e.type == EngineEvent::Type::phoneme) a.push_back(&e);
      for (const EngineEvent& e : reference.alternate_events)
        if (e.type == EngineEvent::Type::phoneme) b.push_back(&e);
      if (a.size() != b.size()) return;
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (a[i]->name != b[i]->name) return;
        const auto x = static_cast<double>(a[i]->sample), y = static_cast<double>(b[i]->sample);
        if (x > anchors.back().first && y > anchors.back().second) anchors.emplace_back(x, y);
      }
      const auto x = static_cast<double>(reference.audio.size());
      const auto y = static_cast<double>(reference.alternate_audio.size());
      if (x > anchors.back().first && y > anchors.back().second) anchors.emplace_back(x, y);
    }
    MfccFeatures mfcc(settings);
    const auto [loudest, statistics] = measure_rendition(mfcc, reference.alternate_audio);
    const auto n = static_cast<std::size_t>(t.coefficients);
    transcript_alignment::Normalisation normal;
    normal.mean = statistics.mean();
    normal.scale.assign(n, 1.0);
    if (t.variance_normalisation > 0) {
      const std::vector<double> variance = statistics.variance();
      for (std::size_t c = 0; c < n; ++c)
        if (variance[c] > 1e-9) normal.scale[c] = std::sqrt(reference_variance[c] / variance[c]);
    }
    const std::set<int> optional(optional_rows.begin(), optional_rows.end());
    alternate.reserve(rows * maker.dimension());
    for (std::size_t row = 0; row < rows; ++row) {
      if (optional.count(static_cast<int>(row))) {
        alternate.insert(alternate.end(), silence.begin(), silence.end());
        continue;
      }
      const double x = row_time[row];
      const auto before = [](double v, const std::pair<double, double>& p) { return v < p.first; };
      auto hi = std::upper_bound(anchors.begin(), anchors.end(), x, before);
      if (hi == anchors.end()) --hi;
      const auto lo = hi == anchors.begin() ? hi : hi - 1;
      const double span = hi->first - lo->first;
      const double y = span > 0 ? lo->second + (x - lo->first) / span * (hi->second - lo->second) : lo->second;
      const double nearest = std::round(mfcc.frame_at(static_cast<SampleIndex>(y)));
      const auto frame = static_cast<std::size_t>(std::clamp<double>(nearest, 0.0, static_cast<double>(mfcc.frames() - 1)));
      maker.make(mfcc, frame, normal, loudest, alternate);
    }
  }

  // Feeds the incoming frames whose deltas can be computed (all of them once the audio ended).
  void feed_frames(bool ended) {
    const auto ahead = static_cast<std::size_t>(t.delta_frames);
    std::vector<float> features;
    while (fed_frames < incoming.frames() && (ended || fed_frames + ahead < incoming.frames())) {
      const std::size_t newest = std::min(incoming.frames() - 1, fed_frames + ahead);
      incoming_loudest = std::max(incoming_loudest, incoming.level_db(newest));
      if (incoming.level_db(fed_frames) >= incoming_loudest - t.speech_level_db)
        incoming_statistics->add(incoming.cepstra(fed_frames));
      incoming_statistics->normalisation(reference_normal, reference_variance, t.variance_normalisation > 0,
                                         incoming_normal);
      if (pitch_vote && pitch_vote->decided() &&
          static_cast<SampleIndex>(newest + 1) * settings.hop >= pitch_vote->decided_at()) {
        // From the first frame fed after the vote (whatever pieces the audio came in).
        if (pitch_vote->median_hz() > t.alternate_above_hz) dtw->compare_with(OnlineDtw::Compare::alternate);
        pitch_vote.reset();
      }
      features.clear();
      maker.make(incoming, fed_frames, incoming_normal, incoming_loudest, features);
      dtw->add(features, is_silent(incoming.level_db(fed_frames), incoming_loudest));
      ++fed_frames;
    }
    take_path();
  }

  void take_path() {
    fixed_cells.clear();
    dtw->take_fixed(fixed_cells);
    for (const OnlineDtw::Cell& cell : fixed_cells) {
      const auto r = static_cast<std::size_t>(cell.row);
      if (first_column[r] < 0) first_column[r] = cell.column;
      last_column[r] = cell.column;
      fixed_row = cell.row;
    }
  }

  double column_sample(double column) const { return (column + 1) * settings.hop - settings.window / 2.0; }

  // Whether the fixed path has moved past `row` (so its columns are all known).
  bool row_fixed(int row) const { return row < fixed_row || (dtw->finished() && row <= fixed_row); }

  // Where a reference sample lies in the incoming audio, if the fixed path says so yet.
  std::optional<double> warp(SampleIndex reference_sample) const {
    const auto s = static_cast<double>(reference_sample);
    // The last row at or before s, and the one after it.
    const auto after = std::upper_bound(row_time.begin(), row_time.end(), s);
    const int above = static_cast<int>(after - row_time.begin());
    const int below = std::max(0, above - 1);
    const int rows = static_cast<int>(row_time.size());
    // The row before's last column and this one's first are final once the path reached it.
    if (above >= rows || above > fixed_row || first_column[static_cast<std::size_t>(above)] < 0) {
      if (!dtw->finished()) return std::nullopt;
      // Past the path's end (the reference's last rows out of reach): the end.
      const int last = last_column[static_cast<std::size_t>(std::min(below, fixed_row))];
      return column_sample(std::max(last, dtw->columns() - 1));
    }
    const double from = last_column[static_cast<std::size_t>(below)];
    const double to = first_column[static_cast<std::size_t>(above)];
    const double span = row_time[static_cast<std::size_t>(above)] - row_time[static_cast<std::size_t>(below)];
    const double fraction = span > 0 ? std::clamp((s - row_time[static_cast<std::size_t>(below)]) / span, 0.0, 1.0) : 1.0;
    return column_sample(from + fraction * (to - from));
  }

  // The lowest sample an item not yet warped can land on: rows past the fixed path's lie at or
  // after its last column (an optional pause half a column before).
  SampleIndex unwarped_bound() const {
    if (!dtw->last_fixed()) return 0;
    return static_cast<SampleIndex>(std::floor(column_sample(dtw->last_fixed()->column - 0.5))) - refine;
  }

  // Whether the incoming speaker paused at an optional pause, once that is known: the path
  // dwelt on its row at least optional_pause_min_ms, or left it sooner.
  std::optional<bool> paused_at(int row) const {
    const int from = first_column[static_cast<std::size_t>(row)], to = last_column[static_cast<std::size_t>(row)];
    const bool long_enough =
        from >= 0 && samples_to_ms(static_cast<SampleIndex>(to - from) * settings.hop, rate) >= t.optional_pause_min_ms;
    if (long_enough) return true;
    if (row_fixed(row) || dtw->finished()) return false;
    return std::nullopt;
  }

  // Moves a warped boundary to its landmark on the incoming audio: within refine_ms of it, and
  // within [low, high].
  SampleIndex refined(SampleIndex warped, Landmark landmark, SampleIndex low, SampleIndex high) const {
    using transcript_alignment::Change;
    const SampleIndex first = std::max(low, warped - refine), last = std::min(high, warped + refine);
    SampleIndex at = warped;
    if (refine > 0 && last > first) switch (landmark.change) {
        case Change::rise:
        case Change::fall: at = steepest_change(warped, first, last, landmark); break;
        case Change::onset:
        case Change::offset: at = pause_edge(warped, first, last, landmark.change == Change::onset); break;
        case Change::midpoint: at = spectral_midpoint(warped, first, last); break;
        case Change::approach: at = spectral_approach(warped, first, last); break;
        case Change::none: break;
      }
    return std::clamp(at, low, std::max(low, high));
  }

  // The steepest rise (fall) of the band's level in [first, last] (the level over a span after
  // each point against the span before), the nearer the warped point the better; then a rise
  // walked back to where it has gone landmark_fraction of the way (where it starts), a fall
  // walked on to where it has gone fall_fraction of the way (where the sound before has
  // stopped: the closure). `warped` if none is large enough.
  SampleIndex steepest_change(SampleIndex warped, SampleIndex first, SampleIndex last, Landmark landmark) const {
    const SampleIndex span = std::max<SampleIndex>(1, ms_to_samples(t.landmark_span_ms, rate));
    const SampleIndex step = std::max<SampleIndex>(1, rate / 1000);
    const std::size_t offset = static_cast<std::size_t>(span / step);
    const SampleIndex lead = static_cast<SampleIndex>(offset) * step;  // the span, in whole steps
    // level[i]: the mean level over the span from first - lead + i * step.
    const std::vector<double> level = audio.levels(landmark.band, first - lead, last, span, step, rate);
    const int direction = landmark.change == transcript_alignment::Change::rise ? 1 : -1;
    double best_score = -std::numeric_limits<double>::infinity();
    SampleIndex best = warped;
    std::size_t best_index = 0;
    for (std::size_t i = 0; i + offset < level.size(); ++i) {
      const SampleIndex at = first + static_cast<SampleIndex>(i) * step;
      if (at > last) break;
      const double change = direction * (level[i + offset] - level[i]);
      if (change < t.landmark_min_db) continue;
      const double score = change - t.landmark_distance_db_per_ms * samples_to_ms(std::abs(at - warped), rate);
      if (score > best_score) {
        best_score = score;
        best = at;
        best_index = i + offset;
      }
    }
    const double fraction = direction > 0 ? t.landmark_fraction : t.fall_fraction;
    if (best_score == -std::numeric_limits<double>::infinity() || fraction == 0.5) return best;
    // The steepest point is the change's middle. Before it: the plateau the change leaves (the
    // extreme level of the spans up to a span back; the span just before already holds part
    // of the change); after it, the span after.
    const std::size_t back = best_index >= 2 * offset ? best_index - 2 * offset : 0;
    const auto plateau = level.begin() + static_cast<std::ptrdiff_t>(back);
    const auto plateau_end = level.begin() + static_cast<std::ptrdiff_t>(best_index - offset + 1);
    const double before = direction < 0 ? *std::max_element(plateau, plateau_end) : *std::min_element(plateau, plateau_end);
    const SampleIndex half = std::max<SampleIndex>(1, span / 2);
    if (fraction > 0.5) {
      // Walked on to where the change has gone `fraction` of the way to the plateau it reaches
      // (the extreme level of the spans from the steepest point up to a span on): where the
      // sound before has stopped.
      const std::vector<double> ahead = audio.levels(landmark.band, best, best + span, span, step, rate);
      const double after = direction < 0 ? *std::min_element(ahead.begin(), ahead.end())
                                         : *std::max_element(ahead.begin(), ahead.end());
      const double threshold = before + fraction * (after - before);
      // The level over half a span centred on each point from the steepest to a span on.
      const std::vector<double> fine = audio.levels(landmark.band, best - half / 2, best + span - half / 2, half, step, rate);
      SampleIndex reached = best;
      for (std::size_t i = 0; i < fine.size(); ++i) {
        const SampleIndex centre = best + static_cast<SampleIndex>(i) * step;
        if (centre > last) break;
        reached = centre;
        if (direction * (fine[i] - threshold) >= 0) break;
      }
      return reached;
    }
    const double threshold = before + fraction * (level[best_index] - before);
    // The level over half a span centred on each point from a span before the steepest on.
    const std::vector<double> fine = audio.levels(landmark.band, best - span - half / 2, best - half / 2, half, step, rate);
    SampleIndex start = best;
    for (std::size_t i = fine.size(); i-- > 0;) {
      const SampleIndex centre = best - span + static_cast<SampleIndex>(i) * step;
      if (centre < first || direction * (fine[i] - threshold) <= 0) break;
      start = centre;
    }
    return start;
  }

  // Where speech starts after a pause (onset) or ends before one: the first (last) point in
  // [first, last] whose level (over a span centred on it) lies pause_margin_db above the
  // pause's floor, the lowest level on its side (up to pause_floor_ms past the search, where
  // the pause goes on). `warped` where speech and pause differ by less than two margins.
  SampleIndex pause_edge(SampleIndex warped, SampleIndex first, SampleIndex last, bool onset) const {
    const SampleIndex span = std::max<SampleIndex>(1, ms_to_samples(t.landmark_span_ms, rate));
    const SampleIndex step = std::max<SampleIndex>(1, rate / 1000);
    const SampleIndex pause = ms_to_samples(t.pause_floor_ms, rate);
    const SampleIndex from = onset ? first - pause : first, to = onset ? last : last + pause;
    const std::vector<double> level = audio.levels(Band::whole, from - span / 2, to - span / 2, span, step, rate);
    const auto at = [&](SampleIndex point) {
      return level.begin() + static_cast<std::ptrdiff_t>(std::min(level.size() - 1, static_cast<std::size_t>((point - from) / step)));
    };
    const auto quiet_begin = onset ? level.begin() : at(warped);
    const auto quiet_end = onset ? at(warped) + 1 : level.end();
    const double quietest = *std::min_element(quiet_begin, quiet_end);
    if (*std::max_element(at(first), at(last) + 1) - quietest < 2 * t.pause_margin_db) return warped;
    const double threshold = quietest + t.pause_margin_db;
    if (onset) {
      for (SampleIndex point = first; point <= last; point += step)
        if (*at(point) >= threshold) return point;
    } else {
      for (SampleIndex point = last; point >= first; point -= step)
        if (*at(point) >= threshold) return point + step;
    }
    return warped;
  }

  // The incoming frame nearest `sample` that is still kept.
  std::size_t frame_of(SampleIndex sample) const {
    return static_cast<std::size_t>(std::clamp<double>(std::round(incoming.frame_at(sample)),
                                                       static_cast<double>(incoming.first_kept()),
                                                       static_cast<double>(incoming.frames() - 1)));
  }
  // The distance of two incoming frames' spectral envelopes (cepstra c1..).
  double envelope_distance(std::size_t a, std::size_t b) const {
    double sum = 0;
    for (std::size_t k = 1; k < static_cast<std::size_t>(t.coefficients); ++k) {
      const double d = double{incoming.cepstra(a)[k]} - incoming.cepstra(b)[k];
      sum += d * d;
    }
    return std::sqrt(sum);
  }

  // Where the incoming spectrum is as near the sound after `warped` (its frame midpoint_ms on)
  // as the sound before (midpoint_ms back): the middle of a glide.
  SampleIndex spectral_midpoint(SampleIndex warped, SampleIndex first, SampleIndex last) const {
    const SampleIndex context = ms_to_samples(t.midpoint_ms, rate);
    const std::size_t before = frame_of(warped - context), after = frame_of(warped + context);
    SampleIndex best = warped;
    double best_gap = std::numeric_limits<double>::infinity();
    for (std::size_t f = frame_of(first); f <= frame_of(last); ++f) {
      const double gap = std::abs(envelope_distance(f, before) - envelope_distance(f, after));
      if (gap < best_gap) {
        best_gap = gap;
        best = std::clamp(incoming.centre(f), first, last);
      }
    }
    return best;
  }

  // Where the incoming spectrum starts moving toward the sound after `warped` (its frame
  // midpoint_ms on): the last frame in [first, warped] still as far from it as the farthest
  // less approach_fraction of that distance (PhonemeAligner's approach rule, on cepstra).
  SampleIndex spectral_approach(SampleIndex warped, SampleIndex first, SampleIndex last) const {
    const std::size_t target = frame_of(warped + ms_to_samples(t.midpoint_ms, rate));
    const std::size_t from = frame_of(first), to = frame_of(std::min(warped, last));
    double farthest = 0;
    for (std::size_t f = from; f <= to; ++f) farthest = std::max(farthest, envelope_distance(f, target));
    for (std::size_t f = to + 1; f-- > from;)
      if (envelope_distance(f, target) >= farthest * (1.0 - t.approach_fraction)) return std::clamp(incoming.centre(f), first, last);
    return warped;
  }

  // Hands out every item whose position is final.
  void release(std::vector<EngineEvent>& out) {
    while (next_item < plan.size()) {
      std::size_t anchor = next_item;
      while (anchor < plan.size() && (!plan[anchor].phoneme() || dropped(anchor))) ++anchor;
      SampleIndex position = 0, release_at = -1;
      Sound sound = Sound::pause;
      if (anchor < plan.size()) {
        const Item& item = plan[anchor];
        const SampleIndex low = emitted_phoneme ? last_phoneme + min_gap : 0;
        if (item.optional_pause) {
          const std::optional<bool> paused = paused_at(item.row);
          if (!paused) return;
          if (!*paused) {
            drop(anchor);
            continue;
          }
          const int from = first_column[static_cast<std::size_t>(item.row)];
          const auto warped = static_cast<SampleIndex>(std::lround(column_sample(from - 0.5)));
          if (!audio_covers(warped)) return;
          position = refined(warped, landmark_between(previous_sound, Sound::pause), low, warped + refine);
        } else {
          sound = sound_of(item.event.name);
          const auto start = warp(item.event.sample);
          if (!start) return;
          const auto warped = static_cast<SampleIndex>(std::lround(*start));
          std::optional<double> released;
          if (item.event.closure > 0) {
            // The release, if the warp has left the closure within release_wait_ms of its
            // start; else (the incoming speaker holds it, or pauses in it) the reference's
            // closure on, within that wait: so that the look-ahead stays bounded. (Decided
            // on positions alone, never on how much audio has come, so that pieces of any
            // size give the same events.)
            const SampleIndex wait = warped + ms_to_samples(t.release_wait_ms, rate);
            released = warp(item.event.sample + item.event.closure);
            if (!released) {
              const SampleIndex fixed =
                  dtw->last_fixed() ? static_cast<SampleIndex>(std::floor(column_sample(dtw->last_fixed()->column))) : 0;
              if (fixed < wait && !dtw->finished()) return;
            }
            if (!released || *released > static_cast<double>(wait))
              released = static_cast<double>(std::min(warped + item.event.closure, wait));
          }
          if (!audio_covers(warped) || (released && !audio_covers(static_cast<SampleIndex>(*released)))) return;
          position = refined(warped, landmark_between(previous_sound, sound), low, warped + refine);
          if (released) {
            // The release: where the level rises into the burst, after the closure's start.
            const auto warped_release = static_cast<SampleIndex>(std::lround(*released));
            // After another stop, a stop's closure is as silent as the one before it (whose
            // release is often too weak to see), and the level's fall is no landmark: the
            // closure starts the reference's closure before the burst. (Stop to stop p50 +42 ->
            // +27 ms on the tuning voice; the same rule after a pause was worse, since there
            // the warp's release itself strays over the silence.)
            // (Within refine_ms of the warped start, as any landmark.)
            const bool silent_closure = sound == Sound::stop && previous_sound == Sound::stop;
            const SampleIndex lowest = std::max(low, warped - refine);
            const SampleIndex earliest = (silent_closure ? lowest : position) + min_gap;
            release_at = refined(std::max(warped_release, earliest), {transcript_alignment::Change::rise}, earliest,
                                 std::max(earliest, warped_release + refine));
            if (silent_closure)
              position = std::max(lowest, release_at - std::max(item.event.closure, min_gap));
          }
        }
      } else {
        if (!finished) return;
        position = end;
      }
      position = std::max({position, emitted_phoneme ? last_phoneme + min_gap : 0, floor});
      if (finished) position = std::min(position, end);
      emit_group(anchor, position, release_at, out);
      if (anchor < plan.size()) previous_sound = sound;
    }
  }

  bool dropped(std::size_t i) const { return std::binary_search(dropped_items.begin(), dropped_items.end(), i); }
  void drop(std::size_t i) { dropped_items.insert(std::upper_bound(dropped_items.begin(), dropped_items.end(), i), i); }

  // How far past a boundary's search the refinement reads: a level's span, a pause's floor,
  // the spectrum midpoint_ms on (and its frame's window), and a step's rounding.
  SampleIndex landmark_reach() const {
    return std::max({ms_to_samples(t.landmark_span_ms, rate), ms_to_samples(t.pause_floor_ms, rate),
                     ms_to_samples(t.midpoint_ms, rate) + settings.window + settings.hop}) +
           2 * rate / 1000;
  }
  // Whether the incoming audio reaches far enough past a warped point to refine it.
  bool audio_covers(SampleIndex warped) const { return finished || warped + refine + landmark_reach() <= received; }

  // Emits items [next_item, anchor] at `position` (those before skip_until only as the
  // phoneme in progress there).
  void emit_group(std::size_t anchor, SampleIndex position, SampleIndex release_at, std::vector<EngineEvent>& out) {
    for (; next_item <= anchor && next_item < plan.size(); ++next_item) {
      if (dropped(next_item)) continue;
      EngineEvent e = plan[next_item].event;
      e.sample = position;
      const bool phoneme = plan[next_item].phoneme();
      if (phoneme) e.closure = release_at >= 0 ? std::max<SampleIndex>(0, release_at - position) : 0;
      if (position < skip_until) {
        // Before the skip: only the phoneme is kept, to start where the skip ends if it is
        // still sounding there.
        if (phoneme) {
          in_progress = e;
          in_progress_release = release_at;
        }
        continue;
      }
      if (in_progress && position > skip_until) {
        EngineEvent p = *in_progress;
        p.sample = skip_until;
        p.closure = std::max<SampleIndex>(0, in_progress_release - skip_until);
        out.push_back(std::move(p));
        last_phoneme = skip_until;
        emitted_phoneme = true;
      }
      in_progress.reset();
      if (phoneme) {
        // The min gap may have been broken by the phoneme put at the skip's end.
        if (emitted_phoneme && position < last_phoneme + min_gap) position = e.sample = last_phoneme + min_gap;
        last_phoneme = position;
        emitted_phoneme = true;
      }
      out.push_back(std::move(e));
      floor = std::max(floor, position);
    }
    floor = std::max(floor, position);
  }

  SampleIndex settled_now() const {
    if (finished) return end;
    SampleIndex s = received;
    if (next_item < plan.size()) s = std::min(s, next_bound());
    return std::max({std::min(s, received), std::min(floor, received), std::min(skip_until, received), settled_floor});
  }

  // The lowest sample the next item can land on.
  SampleIndex next_bound() const {
    std::size_t anchor = next_item;
    while (anchor < plan.size() && (!plan[anchor].phoneme() || dropped(anchor))) ++anchor;
    SampleIndex bound = unwarped_bound();
    if (anchor < plan.size()) {
      const Item& item = plan[anchor];
      if (item.optional_pause) {
        const int from = first_column[static_cast<std::size_t>(item.row)];
        if (from >= 0) bound = static_cast<SampleIndex>(std::floor(column_sample(from - 0.5))) - refine;
      } else if (const auto start = warp(item.event.sample)) {
        bound = static_cast<SampleIndex>(std::floor(*start)) - refine;
      }
    }
    return std::max({bound, floor, emitted_phoneme ? last_phoneme + min_gap : 0});
  }

  ReferenceRendition reference;
  Options options;
  const Tunables& t;
  int rate;
  MfccSettings settings;
  FeatureMaker maker;
  transcript_alignment::Normalisation reference_normal;
  std::vector<double> reference_variance;
  float reference_loudest = 0;
  std::vector<float> alternate;    // the second rendition's features per row (if any), until the warp has them
  std::optional<PitchVote> pitch_vote;  // while the alternate's use is undecided
  std::vector<double> row_time;   // each reference row's sample in the reference
  std::vector<int> optional_rows;
  std::vector<Item> plan;
  MfccFeatures incoming;
  IncomingAudio audio;
  std::size_t fed_frames = 0;
  std::optional<transcript_alignment::CepstralStatistics> incoming_statistics;
  transcript_alignment::Normalisation incoming_normal;
  float incoming_loudest = 0;
  std::optional<OnlineDtw> dtw;
  std::vector<OnlineDtw::Cell> fixed_cells;  // (kept to save allocations)
  std::vector<int> first_column, last_column;  // per reference row, on the fixed path
  int fixed_row = -1;
  SampleIndex refine;
  SampleIndex min_gap;
  std::size_t next_item = 0;
  std::vector<std::size_t> dropped_items;  // optional pauses not taken, sorted
  Sound previous_sound = Sound::pause;
  SampleIndex received = 0;
  SampleIndex floor = 0;  // no event goes before the last one handed out
  SampleIndex last_phoneme = 0;
  bool emitted_phoneme = false;
  SampleIndex skip_until = 0;
  std::optional<EngineEvent> in_progress;  // the last phoneme skipped over
  SampleIndex in_progress_release = -1;
  SampleIndex settled_floor = 0;  // settled() never goes back
  bool finished = false;
  SampleIndex end = 0;
};

TranscriptAligner::TranscriptAligner(ReferenceRendition reference, Options options)
    : state_(std::make_unique<State>(std::move(reference), std::move(options))) {}

TranscriptAligner::~TranscriptAligner() = default;

void TranscriptAligner::add(std::span<const std::int16_t> audio) {
  State& s = *state_;
  if (s.finished) return;
  s.incoming.add(audio);
  s.audio.append(audio);
  s.received += static_cast<SampleIndex>(audio.size());
  if (s.pitch_vote) s.pitch_vote->add(audio);
  s.feed_frames(false);
  // The refinement looks back at most refine_ms and a span (and its filters' 10 ms to settle)
  // from any point still to come.
  const SampleIndex needed = std::min(s.floor, s.next_bound()) - s.refine - s.landmark_reach() - s.rate / 50;
  s.audio.forget_before(needed);
  // The frames too (the spectral landmarks look midpoint_ms either side of a boundary; the
  // deltas of frames not yet fed, delta_frames back).
  const double frame = std::min(s.incoming.frame_at(needed - ms_to_samples(s.t.midpoint_ms, s.rate)),
                                static_cast<double>(s.fed_frames) - s.t.delta_frames - 1);
  if (frame > 0) s.incoming.forget_before(static_cast<std::size_t>(frame));
  s.settled_floor = s.settled_now();
}

void TranscriptAligner::take(std::vector<EngineEvent>& out) {
  state_->release(out);
  state_->settled_floor = state_->settled_now();
}

SampleIndex TranscriptAligner::settled() const { return state_->settled_now(); }

void TranscriptAligner::skip_to(SampleIndex until) {
  State& s = *state_;
  s.skip_until = std::max(s.skip_until, until);
  s.settled_floor = s.settled_now();
}

void TranscriptAligner::finish(SampleIndex end) {
  State& s = *state_;
  if (s.finished) return;
  // The last frames' windows and deltas see the end, as the reference's did.
  s.incoming.add(std::vector<std::int16_t>(static_cast<std::size_t>(s.settings.window), 0));
  s.feed_frames(true);
  s.dtw->finish();
  s.take_path();
  s.finished = true;
  s.end = std::max(end, s.floor);
}

double TranscriptAligner::mean_distance() const { return state_->dtw->mean_distance(); }

double TranscriptAligner::contrast() const { return state_->dtw->speech_contrast(); }

double TranscriptAligner::disagreement() const {
  const OnlineDtw& dtw = *state_->dtw;
  return dtw.speech_columns() == 0 ? 0.0
                                   : static_cast<double>(dtw.disagreements()) / static_cast<double>(dtw.speech_columns());
}

bool TranscriptAligner::mismatched() const {
  const State& s = *state_;
  const double speech_ms = static_cast<double>(s.dtw->speech_columns()) * samples_to_ms(s.settings.hop, s.rate);
  if (speech_ms < s.t.mismatch_min_ms) return false;
  return contrast() > s.t.mismatch_contrast || disagreement() > s.t.mismatch_disagreement;
}

SampleIndex TranscriptAligner::look_ahead() const {
  const State& s = *state_;
  // The warp fixes a column `hold` (in whole frames) behind the newest frame fed, which waits
  // for its deltas' frames, whose window ends at the audio received (less a partial hop).
  const SampleIndex hop = s.settings.hop;
  const SampleIndex hold = static_cast<SampleIndex>(std::ceil(static_cast<double>(s.options.hold) / static_cast<double>(hop))) * hop;
  const SampleIndex fixed_behind = hold + s.settings.window / 2 + static_cast<SampleIndex>(s.t.delta_frames + 1) * hop;
  // An item then waits, past where the fixed path reaches it: a stop for its release (at most
  // release_wait_ms), an optional pause for the speaker's pause to be long enough; and it may
  // land refine_ms before where it was warped.
  const SampleIndex wait = std::max(ms_to_samples(s.t.release_wait_ms, s.rate),
                                    ms_to_samples(s.t.optional_pause_min_ms, s.rate) + hop / 2 + 1);
  const SampleIndex covered = s.refine + s.landmark_reach();
  return s.refine + std::max(fixed_behind + wait, covered);
}

std::uint64_t TranscriptAligner::cells_computed() const { return state_->dtw->cells_computed(); }

}  // namespace avspeech
