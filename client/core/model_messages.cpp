#include "client/core/model_messages.hpp"

#include <algorithm>
#include <stdexcept>

#include "common/anchor_proto.hpp"
#include "common/timeline_proto.hpp"

namespace avspeech {

ServerExpression from_proto(const v1::Expression& e) {
  const int emotion = v1::Emotion_IsValid(e.emotion()) ? e.emotion() : 0;
  return {static_cast<animation::Expression>(std::clamp<int>(emotion, 0, animation::kExpressionCount - 1)),
          std::min(e.intensity_percent(), 100u) / 100.0};
}

bool apply(DisplayModel& model, const v1::Envelope& message) {
  if (message.has_timeline()) {
    const auto& t = message.timeline();
    try {
      model.add_timeline(t.utterance(), t.sample_rate(), from_proto(t));
    } catch (const std::invalid_argument&) {
      // Values outside the model (an unknown viseme): the chunk is dropped like any other misfit.
    }
    return true;
  }
  if (message.has_anchor()) {
    model.add_anchor(from_proto(message.anchor()));
    return true;
  }
  if (message.has_expression()) {
    model.set_expression(from_proto(message.expression()));
    return true;
  }
  return false;
}

}  // namespace avspeech
