#include "common/speech_engine/synthesis/prosody_tracker.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/json_fields.hpp"
#include "common/speech_engine/synthesis/aubio_objects.hpp"

namespace avspeech {
namespace {

constexpr char kShippedText[] =
#include "shipped_prosody_settings.inc"
    ;

struct NumberKey {
  const char* name;
  double ProsodySettings::*member;
  double low, high;
};
constexpr std::array<NumberKey, 7> kNumberKeys{{
    {"hop_ms", &ProsodySettings::hop_ms, 1, 100},
    {"window_ms", &ProsodySettings::window_ms, 5, 500},
    {"min_f0_hz", &ProsodySettings::min_f0_hz, 20, 2000},
    {"max_f0_hz", &ProsodySettings::max_f0_hz, 20, 4000},
    {"min_confidence", &ProsodySettings::min_confidence, 0, 1},
    {"silence_db", &ProsodySettings::silence_db, -200, 0},
    {"loudness_floor_db", &ProsodySettings::loudness_floor_db, -200, 0},
}};
// aubio 0.4.9's pitch methods.
constexpr std::array<std::string_view, 7> kMethods{"yinfft", "yin", "yinfast", "mcomb", "fcomb", "schmitt", "specacf"};

// A tenth of a hertz or a decibel: finer than anything the face follows, and a short number
// in the protocol's JSON.
float tenths(double v) { return static_cast<float>(std::round(v * 10) / 10); }

}  // namespace

ProsodySettings prosody_settings_from(std::string_view json_text, const std::string& name) {
  const JsonFields fields(name);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(name + ": not JSON (" + e.what() + ")");
  }
  if (!json.is_object()) throw std::invalid_argument(name + ": not a JSON object");
  ProsodySettings s;
  std::set<std::string> given;
  for (const auto& item : json.items()) {
    const std::string& key = item.key();  // (a name, not a structured binding: clang 14's lambdas cannot take those)
    const nlohmann::json& value = item.value();
    if (key == "note") continue;
    if (key == "method") {
      s.method = fields.text(value, key);
      if (std::find(kMethods.begin(), kMethods.end(), s.method) == kMethods.end())
        fields.bad(key, "not one of aubio's pitch methods (yinfft, yin, yinfast, mcomb, fcomb, schmitt, specacf)");
    } else {
      const auto k = std::find_if(kNumberKeys.begin(), kNumberKeys.end(), [&](const NumberKey& n) { return key == n.name; });
      if (k == kNumberKeys.end()) fields.bad(key, "not a prosody setting");
      s.*(k->member) = fields.number(value, key, k->low, k->high);
    }
    given.insert(key);
  }
  if (!given.count("method")) fields.bad("method", "missing");
  for (const NumberKey& k : kNumberKeys)
    if (!given.count(k.name)) fields.bad(k.name, "missing");
  if (s.min_f0_hz >= s.max_f0_hz) fields.bad("max_f0_hz", "must be above min_f0_hz");
  // A pitch detector sees a period only if the window holds two of them.
  if (s.window_ms < 2000 / s.min_f0_hz) fields.bad("window_ms", "shorter than two periods of min_f0_hz");
  // Frames overlap by half a window at least, so that a change between two frames' centres
  // lies in both of their windows.
  if (s.window_ms < 2 * s.hop_ms) fields.bad("window_ms", "shorter than two hops (2 x hop_ms)");
  return s;
}

const ProsodySettings& shipped_prosody_settings() {
  // Parsed once, on first use; never changed after (a constant, not shared mutable state).
  static const ProsodySettings shipped = prosody_settings_from(kShippedText, "data/speech/prosody.json");
  return shipped;
}

// aubio is handed each frame's whole window (its hop is the window, so it keeps no audio of
// its own): a frame below silence_db, which cannot be voiced, then skips the detector, and
// eSpeak NG's pauses are digital silence. (For the methods that keep no state from frame to
// frame, which is all but "schmitt", this gives what a detector fed every hop gives.)
struct ProsodyTracker::Detector {
  aubio::Pitch pitch;
  aubio::Vector out;

  Detector(const ProsodySettings& s, SampleIndex window, int sample_rate)
      : pitch(new_aubio_pitch(s.method.c_str(), static_cast<uint_t>(window), static_cast<uint_t>(window),
                              static_cast<uint_t>(sample_rate))),
        out(new_fvec(1)) {
    if (!pitch || !out)
      throw std::invalid_argument("aubio cannot make a \"" + s.method + "\" pitch detector for a " +
                                  std::to_string(window) + "-sample window");
    aubio_pitch_set_unit(pitch.get(), "Hz");
    aubio_pitch_set_silence(pitch.get(), static_cast<smpl_t>(s.silence_db));
  }
};

ProsodyTracker::ProsodyTracker(const ProsodySettings& settings, int sample_rate)
    : settings_(settings),
      sample_rate_(sample_rate),
      hop_(std::max<SampleIndex>(1, std::llround(settings.hop_ms * sample_rate / 1000.0))),
      window_(std::max<SampleIndex>(2, std::llround(settings.window_ms * sample_rate / 1000.0) / 2 * 2)),
      lead_blocks_((window_ / 2 + hop_ - 1) / hop_),
      detector_(std::make_unique<Detector>(settings, window_, sample_rate)) {
  block_.reserve(static_cast<std::size_t>(hop_));
  restart();
}

void ProsodyTracker::restart() {
  // Frame 0's window starts window/2 before the utterance, where there is silence: the
  // padding makes the window of each frame end exactly with a block.
  block_.assign(static_cast<std::size_t>(lead_blocks_ * hop_ - window_ / 2), 0.0F);
  recent_.assign(static_cast<std::size_t>(window_), 0.0F);
  blocks_fed_ = 0;
  measured_ = 0;
  frames_.clear();
}

ProsodyTracker::~ProsodyTracker() = default;

void ProsodyTracker::add(std::span<const std::int16_t> audio) {
  while (!audio.empty()) {
    const std::size_t take = std::min(audio.size(), static_cast<std::size_t>(hop_) - block_.size());
    for (const std::int16_t s : audio.first(take)) block_.push_back(static_cast<float>(s) / 32768.0F);
    audio = audio.subspan(take);
    if (block_.size() == static_cast<std::size_t>(hop_)) feed_block();
  }
}

void ProsodyTracker::finish(SampleIndex end) {
  const SampleIndex frames = (std::max<SampleIndex>(end, 0) + hop_ - 1) / hop_;
  while (measured_ < frames) {
    block_.push_back(0.0F);
    if (block_.size() == static_cast<std::size_t>(hop_)) feed_block();
  }
}

std::vector<ProsodyFrame> ProsodyTracker::take_before(SampleIndex end) {
  const auto split = std::find_if(frames_.begin(), frames_.end(), [end](const ProsodyFrame& f) { return f.position >= end; });
  std::vector<ProsodyFrame> taken(frames_.begin(), split);
  frames_.erase(frames_.begin(), split);
  return taken;
}

void ProsodyTracker::feed_block() {
  std::copy(recent_.begin() + hop_, recent_.end(), recent_.begin());
  std::copy(block_.begin(), block_.end(), recent_.end() - hop_);
  block_.clear();
  // After B blocks the window ends at sample (B - lead) * hop + window / 2: frame B - lead's.
  if (++blocks_fed_ - lead_blocks_ == measured_) measure_frame();
}

void ProsodyTracker::measure_frame() {
  double energy = 0;
  for (const float s : recent_) energy += static_cast<double>(s) * s;
  energy /= static_cast<double>(window_);
  const double db = energy > 0 ? std::max(settings_.loudness_floor_db, 10 * std::log10(energy)) : settings_.loudness_floor_db;
  double f0 = 0, confidence = 0;
  if (db >= settings_.silence_db) {
    const fvec_t window{static_cast<uint_t>(window_), recent_.data()};
    aubio_pitch_do(detector_->pitch.get(), &window, detector_->out.get());
    f0 = detector_->out->data[0];
    confidence = aubio_pitch_get_confidence(detector_->pitch.get());
  }
  const bool voiced = db >= settings_.silence_db && confidence >= settings_.min_confidence && f0 >= settings_.min_f0_hz &&
                      f0 <= settings_.max_f0_hz;
  frames_.push_back({measured_ * hop_, voiced ? tenths(f0) : 0.0F, tenths(db)});
  ++measured_;
}

}  // namespace avspeech
