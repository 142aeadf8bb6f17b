#pragma once
// One frame as a line of the frame log (--frame-log): JSON with the instant it is seen, the
// clock estimate, the audio position, phoneme, viseme and pose. The native display writes
// them to a file; the browser display hands them to its tests and the benchmark, so both
// are judged by the same analysis (bench/sync/sync_analysis.py).
#include <string>

#include "client/core/frame_composer.hpp"

namespace avspeech {

std::string frame_log_line(LocalTime seen, const SpeechView& view, const Frame& frame, int sample_rate, bool flash);

}  // namespace avspeech
