#pragma once
// Conversion between the timeline model and its protobuf form (wire and files).
#include <filesystem>
#include <optional>

#include "avspeech/v1/timeline.pb.h"
#include "common/timeline.hpp"

namespace avspeech {

// Viseme by viseme name (-Wswitch catches one added on this side only).
v1::Viseme to_proto(Viseme viseme);
std::optional<Viseme> from_proto(v1::Viseme viseme);  // nothing for a value outside the model

v1::TimelineChunk to_proto(const TimelineChunk& chunk, UtteranceId utterance, int sample_rate);
// Throws std::invalid_argument for values outside the model (unknown viseme, negative times).
TimelineChunk from_proto(const v1::TimelineChunk& message);
// A whole timeline written as one chunk in protobuf JSON (`avspeech render --timeline`).
// Throws std::runtime_error naming the file, std::invalid_argument for a bad chunk.
UtteranceTimeline read_timeline_file(const std::filesystem::path& path);

}  // namespace avspeech
