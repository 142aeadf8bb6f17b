#include "client/core/model_messages.hpp"

#include <algorithm>
#include <stdexcept>

#include "common/anchor_proto.hpp"
#include "common/timeline_proto.hpp"

namespace avspeech {

EmotionSetting from_proto(const v1::Expression& e) {
  const int emotion = v1::Emotion_IsValid(e.emotion()) ? e.emotion() : 0;
  return {static_cast<animation::Expression>(std::clamp<int>(emotion, 0, animation::kExpressionCount - 1)),
          std::min(e.intensity_percent(), 100u) / 100.0};
}

std::optional<TimelineMessage> timeline_of(const v1::TimelineChunk& message) {
  try {
    return TimelineMessage{message.utterance(), message.sample_rate(), from_proto(message)};
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

bool apply(DisplayModel& model, const v1::Envelope& message) {
  if (message.has_timeline()) {
    if (const auto t = timeline_of(message.timeline())) model.add_timeline(t->utterance, t->sample_rate, t->chunk);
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
