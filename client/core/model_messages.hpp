#pragma once
// The protocol's messages into a DisplayModel (native clients; the browser's page maps its
// JSON onto the same model calls).
#include "avspeech/v1/protocol.pb.h"
#include "client/core/display_model.hpp"

namespace avspeech {

// Timelines, anchors and expressions go into the model; any other message is left alone
// (returns false). A timeline that does not fit the model is ignored, as the model's rules say.
bool apply(DisplayModel& model, const v1::Envelope& message);

ServerExpression from_proto(const v1::Expression& expression);

}  // namespace avspeech
