#include "common/speech_engine/listen/audio_input_settings.hpp"

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace avspeech {
namespace {

constexpr const char* kShippedText =
#include "shipped_audio_input_settings.inc"
    ;

double number(const nlohmann::json& object, const char* key, double low, double high) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number())
    throw std::runtime_error(std::string("data/speech/audio-input.json: ") + key + " is missing or not a number");
  const double v = it->get<double>();
  if (v < low || v > high)
    throw std::runtime_error(std::string("data/speech/audio-input.json: ") + key + " is out of range");
  return v;
}

std::chrono::milliseconds ms(const nlohmann::json& object, const char* key, double low, double high) {
  return std::chrono::milliseconds(static_cast<long long>(number(object, key, low, high)));
}

AudioInputSettings parse(const char* text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  AudioInputSettings s;
  const nlohmann::json& look_ahead = j.at("look_ahead_ms");
  s.look_ahead_transcript = ms(look_ahead, "transcript", 0, 5000);
  s.look_ahead_recognition = ms(look_ahead, "recognition", 0, 5000);
  s.look_ahead_loudness = ms(look_ahead, "loudness", 0, 5000);
  const nlohmann::json& requested = j.at("requested_look_ahead_ms");
  s.requested_look_ahead_min = ms(requested, "min", 10, 5000);
  s.requested_look_ahead_max = ms(requested, "max", 10, 60000);
  const nlohmann::json& lead = j.at("finder_lead_ms");
  s.finder_lead_transcript = ms(lead, "transcript", 0, 5000);
  s.finder_lead_recognition = ms(lead, "recognition", 0, 5000);
  s.min_finder_hold = ms(j, "min_finder_hold_ms", 1, 1000);
  s.low_water = ms(j, "low_water_ms", 5, 1000);
  s.forced_step = ms(j, "forced_step_ms", 5, 1000);
  s.take_wait = ms(j, "take_wait_ms", 1, 100);
  s.max_buffered = ms(j, "max_buffered_ms", 100, 600000);
  s.max_total = ms(j, "max_total_ms", 1000, 86400000);
  const nlohmann::json& l = j.at("loudness");
  s.loudness = LoudnessSettings{number(l, "frame_ms", 1, 100), number(l, "silence_db", -120, 0),
                                number(l, "rest_below_peak_db", 1, 120), number(l, "open_below_peak_db", 0, 120),
                                number(l, "min_run_ms", 0, 1000)};
  const nlohmann::json& v = j.at("live");
  LiveInputSettings& live = s.live;
  live.look_ahead = ms(v, "look_ahead_ms", 0, 5000);
  live.frame = ms(v, "frame_ms", 1, 100);
  live.onset_db = number(v, "onset_db", -120, 0);
  live.release_db = number(v, "release_db", -120, 0);
  live.onset = ms(v, "onset_ms", 0, 2000);
  live.pre_roll = ms(v, "pre_roll_ms", 0, 5000);
  live.hangover = ms(v, "hangover_ms", 10, 60000);
  live.max_utterance = ms(v, "max_utterance_ms", 1000, 3600000);
  live.piece = ms(v, "piece_ms", 1, 1000);
  live.drain_period = ms(v, "drain_period_ms", 1, 100);
  live.capture_buffer = ms(v, "capture_buffer_ms", 100, 60000);
  live.capture_latency = ms(v, "capture_latency_ms", 0, 1000);
  // The voice that opened an utterance must be in it, and what keeps it open must be no louder
  // than what opens it; the reader must come round well before the buffer between it and the
  // callback fills.
  if (s.requested_look_ahead_min > s.requested_look_ahead_max)
    throw std::runtime_error("data/speech/audio-input.json: requested_look_ahead_ms.min is above its max");
  if (live.look_ahead.count() != 0 &&
      (live.look_ahead < s.requested_look_ahead_min || live.look_ahead > s.requested_look_ahead_max))
    throw std::runtime_error("data/speech/audio-input.json: live.look_ahead_ms is outside requested_look_ahead_ms");
  if (live.pre_roll < live.onset)
    throw std::runtime_error("data/speech/audio-input.json: live.pre_roll_ms must be at least live.onset_ms");
  if (live.release_db > live.onset_db)
    throw std::runtime_error("data/speech/audio-input.json: live.release_db must not be above live.onset_db");
  if (live.capture_buffer < 10 * live.drain_period)
    throw std::runtime_error("data/speech/audio-input.json: live.capture_buffer_ms must be 10 drain periods at least");
  return s;
}

}  // namespace

const AudioInputSettings& shipped_audio_input_settings() {
  // Parsed once, on first use; never changed after (a constant, not shared mutable state).
  static const AudioInputSettings shipped = parse(kShippedText);
  return shipped;
}

std::optional<std::string> look_ahead_problem(const AudioInputSettings& settings, std::uint64_t asked_ms) {
  const auto low = static_cast<std::uint64_t>(settings.requested_look_ahead_min.count());
  const auto high = static_cast<std::uint64_t>(settings.requested_look_ahead_max.count());
  if (asked_ms >= low && asked_ms <= high) return std::nullopt;
  return "look_ahead_ms is " + std::to_string(asked_ms) + "; it must be " + std::to_string(low) + " to " +
         std::to_string(high);
}

}  // namespace avspeech
