#pragma once
// The name of the timeline mark at each calibration click's first sample: the server puts
// it there, displays flash on it (docs/protocol.md, section 8.1). Part of the protocol.
#include <string_view>

namespace avspeech {

inline constexpr std::string_view kCalibrationClickMark = "calibration:click";

}  // namespace avspeech
