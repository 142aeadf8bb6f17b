#include "client/engine/engine_config.hpp"

#include <chrono>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace avspeech::engine {
namespace {

using Json = nlohmann::json;

[[noreturn]] void bad(const std::string& key, const std::string& why) {
  throw std::invalid_argument("engine config \"" + key + "\": " + why);
}

std::string string_of(const Json& v, const std::string& key) {
  if (!v.is_string()) bad(key, "expected a string");
  return v.get<std::string>();
}

bool bool_of(const Json& v, const std::string& key) {
  if (!v.is_boolean()) bad(key, "expected true or false");
  return v.get<bool>();
}

double number_of(const Json& v, const std::string& key, double low, double high) {
  if (!v.is_number()) bad(key, "expected a number");
  const double d = v.get<double>();
  if (!(d >= low && d <= high)) bad(key, "expected " + std::to_string(low) + " to " + std::to_string(high));
  return d;
}

// A whole count (or duration in its unit) within [low, high].
template <typename T>
T count_of(const Json& v, const std::string& key, double low, double high) {
  const double d = number_of(v, key, low, high);
  if (d != static_cast<double>(static_cast<long long>(d))) bad(key, "expected a whole number");
  return static_cast<T>(d);
}

void read_clock(const Json& clock, EngineConfig& c) {
  if (!clock.is_object()) bad("clock", "expected an object");
  auto& o = c.clock;
  constexpr double kDay = 86'400.0;
  for (const auto& [key, v] : clock.items()) {
    const std::string k = "clock." + key;
    if (key == "keep") c.exchange.keep = bool_of(v, k);
    else if (key == "warm_up") c.exchange.warm_up = bool_of(v, k);
    else if (key == "window") o.window = count_of<std::size_t>(v, k, 1, 1 << 20);
    else if (key == "burst_samples") o.burst_samples = count_of<int>(v, k, 0, 1 << 20);
    else if (key == "burst_interval_ms") o.burst_interval = std::chrono::milliseconds(count_of<long>(v, k, 1, kDay * 1e3));
    else if (key == "interval_ms") o.interval = std::chrono::milliseconds(count_of<long>(v, k, 1, kDay * 1e3));
    else if (key == "unsettled_interval_ms") o.unsettled_interval = std::chrono::milliseconds(count_of<long>(v, k, 1, kDay * 1e3));
    else if (key == "settled_bound_us") o.settled_bound = std::chrono::microseconds(count_of<long>(v, k, 0, kDay * 1e6));
    else if (key == "max_drift_ppm") o.max_drift_ppm = number_of(v, k, 0, 1e6);
    else if (key == "drift_min_span_s") o.drift_min_span = std::chrono::seconds(count_of<long>(v, k, 0, kDay));
    else if (key == "drift_max_uncertainty_ppm") o.drift_max_uncertainty_ppm = number_of(v, k, 0, 1e6);
    else if (key == "slew_ppm") o.slew_ppm = number_of(v, k, 0, 1e6);
    else if (key == "step_threshold_ms") o.step_threshold = std::chrono::milliseconds(count_of<long>(v, k, 0, kDay * 1e3));
    else bad(k, "unknown key");
  }
}

}  // namespace

EngineConfig parse_engine_config(std::string_view text) {
  EngineConfig c;
  if (text.empty()) return c;
  const Json config = Json::parse(text.begin(), text.end(), nullptr, false);
  if (config.is_discarded()) throw std::invalid_argument("engine config: not JSON");
  if (!config.is_object()) throw std::invalid_argument("engine config: expected a JSON object");
  for (const auto& [key, v] : config.items()) {
    if (key == "face") {
      if (!v.is_null()) c.face_text = string_of(v, key);
    } else if (key == "motion") c.motion = string_of(v, key);
    else if (key == "role") c.role = string_of(v, key);
    else if (key == "name") c.name = string_of(v, key);
    else if (key == "token") c.token = string_of(v, key);
    else if (key == "kept_utterances") c.kept_utterances = count_of<std::size_t>(v, key, 1, 1 << 16);
    else if (key == "clock") read_clock(v, c);
    else bad(key, "unknown key");
  }
  return c;
}

}  // namespace avspeech::engine
