#pragma once
// The protocol's messages into a DisplayModel (native clients; the browser's page maps its
// JSON onto the same model calls).
#include <optional>

#include "avspeech/v1/protocol.pb.h"
#include "client/core/display_model.hpp"

namespace avspeech {

// Timelines, anchors and expressions go into the model; any other message is left alone
// (returns false). A timeline that does not fit the model is ignored, as the model's rules say.
bool apply(DisplayModel& model, const v1::Envelope& message);

// A timeline message as the model takes it; nullopt when its values are outside the model
// (an unknown viseme): such a chunk is ignored like any other that does not fit.
struct TimelineMessage {
  UtteranceId utterance = 0;
  int sample_rate = 0;
  TimelineChunk chunk;
};
std::optional<TimelineMessage> timeline_of(const v1::TimelineChunk& message);

EmotionSetting from_proto(const v1::Expression& expression);

}  // namespace avspeech
