#pragma once
// The clock estimator's tunables, whose one home is data/clock/estimator.json (each with
// its reason there). The file is compiled in, so every display (native, browser, Python)
// starts from the same values without finding a file at run time; a display changes one
// through its engine config (avspeech_engine.h, "clock").
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "common/clock_estimator.hpp"

namespace avspeech {

class JsonFields;  // common/json_fields.hpp (not included: nlohmann/json.hpp is heavy to parse)

// The values of data/clock/estimator.json as built.
const ClockEstimator::Options& shipped_clock_options();

// Sets the option `key` (the file's name for it) from `value`; false when `key` names no
// estimator option. Throws std::invalid_argument (through `fields`, naming `name`) for a
// value of the wrong type or out of range.
bool set_clock_option(ClockEstimator::Options& options, const std::string& key, const nlohmann::json& value,
                      const JsonFields& fields, const std::string& name);

// `text` (a JSON object of options, as the data file) applied over `base`. With
// `require_all`, every option must be given (the data file is their only home).
ClockEstimator::Options clock_options_from(const std::string& text, ClockEstimator::Options base, bool require_all);

}  // namespace avspeech
