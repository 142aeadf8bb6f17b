#include "common/clock_options.hpp"

#include <chrono>
#include <cstddef>
#include <iterator>

#include <nlohmann/json.hpp>

#include "common/json_fields.hpp"

namespace avspeech {
namespace {

using Json = nlohmann::json;
using Options = ClockEstimator::Options;
constexpr double kDay = 86'400.0;

struct Key {
  const char* name;
  void (*set)(Options&, const Json&, const JsonFields&, const std::string&);
};

// (Captureless lambdas: plain function pointers in a constant table.)
constexpr Key kKeys[] = {
    {"window", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.window = f.count<std::size_t>(v, k, 1, 1 << 20);
     }},
    {"burst_samples", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.burst_samples = f.count<int>(v, k, 0, 1 << 20);
     }},
    {"burst_interval_ms", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.burst_interval = std::chrono::milliseconds(f.count<long>(v, k, 1, kDay * 1e3));
     }},
    {"interval_ms", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.interval = std::chrono::milliseconds(f.count<long>(v, k, 1, kDay * 1e3));
     }},
    {"unsettled_interval_ms", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.unsettled_interval = std::chrono::milliseconds(f.count<long>(v, k, 1, kDay * 1e3));
     }},
    {"settled_bound_us", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.settled_bound = std::chrono::microseconds(f.count<long>(v, k, 0, kDay * 1e6));
     }},
    {"max_drift_ppm", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.max_drift_ppm = f.number(v, k, 0, 1e6);
     }},
    {"drift_min_span_s", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.drift_min_span = std::chrono::seconds(f.count<long>(v, k, 0, kDay));
     }},
    {"drift_max_uncertainty_ppm", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.drift_max_uncertainty_ppm = f.number(v, k, 0, 1e6);
     }},
    {"slew_ppm", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.slew_ppm = f.number(v, k, 0, 1e6);
     }},
    {"step_threshold_ms", [](Options& o, const Json& v, const JsonFields& f, const std::string& k) {
       o.step_threshold = std::chrono::milliseconds(f.count<long>(v, k, 0, kDay * 1e3));
     }},
};

const Key* find_key(const std::string& name) {
  for (const Key& k : kKeys)
    if (name == k.name) return &k;
  return nullptr;
}

constexpr const char kShippedText[] =
#include "shipped_clock_options.inc"
    ;

}  // namespace

bool set_clock_option(Options& options, const std::string& key, const Json& value, const JsonFields& fields,
                      const std::string& name) {
  const Key* k = find_key(key);
  if (!k) return false;
  k->set(options, value, fields, name);
  return true;
}

Options clock_options_from(const std::string& text, Options base, bool require_all) {
  const JsonFields fields("clock options");
  const Json object = Json::parse(text, nullptr, false);
  if (object.is_discarded() || !object.is_object()) throw std::invalid_argument("clock options: expected a JSON object");
  std::size_t given = 0;
  for (const auto& item : object.items()) {
    if (item.key() == "note") continue;  // the reasons, for people
    if (!set_clock_option(base, item.key(), item.value(), fields, item.key())) fields.bad(item.key(), "unknown key");
    ++given;
  }
  if (require_all && given != std::size(kKeys)) {
    for (const Key& k : kKeys)
      if (!object.contains(k.name)) fields.bad(k.name, "missing");
  }
  return base;
}

const Options& shipped_clock_options() {
  // Parsed once, on first use; never changed after (a constant, not shared mutable state).
  static const Options shipped = clock_options_from(kShippedText, Options{}, true);
  return shipped;
}

}  // namespace avspeech
