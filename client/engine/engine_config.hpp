#pragma once
// What a display engine is made with (avspeech_engine.h, avs_engine_create: its config JSON).
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "client/core/clock_exchange.hpp"
#include "common/clock_options.hpp"

namespace avspeech::engine {

struct EngineConfig {
  std::optional<std::string> face_text;  // none: the default face (native builds only)
  std::string motion = "coarticulation";
  bool still = false;  // no head motion or gaze, blinks on the rest schedule alone (--still)
  std::string role = "ROLE_DISPLAY";
  std::string name = "avspeech display";
  std::string token;
  std::size_t kept_utterances = 8;
  ClockExchange::Options exchange{.keep = true, .warm_up = true};
  ClockEstimator::Options clock = shipped_clock_options();  // data/clock/estimator.json
};

// Throws std::invalid_argument naming the key for anything that is not as documented in
// avspeech_engine.h (an unknown key too: a misspelt option is not silently ignored).
EngineConfig parse_engine_config(std::string_view json);

}  // namespace avspeech::engine
