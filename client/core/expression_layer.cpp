#include "client/core/expression_layer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

namespace avspeech {
namespace {

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

}  // namespace

std::optional<EmotionSetting> parse_emotion_mark(std::string_view name) {
  constexpr std::string_view prefix = "emotion:";
  if (name.substr(0, prefix.size()) != prefix) return std::nullopt;
  name.remove_prefix(prefix.size());
  const auto colon = name.find(':');
  const auto expression = animation::expression_from_name(name.substr(0, colon));
  if (!expression) return std::nullopt;
  int percent = 100;
  if (colon != std::string_view::npos) {
    const auto digits = name.substr(colon + 1);
    if (std::from_chars(digits.data(), digits.data() + digits.size(), percent).ec != std::errc{}) return std::nullopt;
  }
  return EmotionSetting{*expression, std::clamp(percent, 0, 100) / 100.0};
}

double ExpressionLayer::question_envelope(double ramp, const UtteranceTimeline* timeline, SampleIndex position) {
  if (!timeline) return 0;
  const SentenceStart* sentence = timeline->sentence_at(position);
  if (!sentence || !sentence->question) return 0;
  const double rate = timeline->sample_rate();
  // The sentence ends where the next one starts, or with the utterance.
  SampleIndex end = timeline->covered_end();
  for (const auto& s : timeline->sentences())
    if (s.start > sentence->start) {
      end = s.start;
      break;
    }
  const double in = static_cast<double>(position - sentence->start) / rate / ramp;
  const double out = static_cast<double>(end - position) / rate / ramp;
  return smoothstep(in) * (timeline->finished() || end < timeline->covered_end() ? smoothstep(out) : 1.0);
}

double ExpressionLayer::question_brows(const animation::MotionTunables& tunables, const UtteranceTimeline* timeline,
                                       SampleIndex position) {
  return tunables.question_brow_raise * question_envelope(tunables.question_brow_ramp, timeline, position);
}

EmotionSetting ExpressionLayer::emotion(const UtteranceTimeline* timeline, SampleIndex position, EmotionSetting server) {
  if (!timeline) return server;
  const auto& marks = timeline->marks();
  for (auto it = marks.rbegin(); it != marks.rend(); ++it) {
    if (it->position > position) continue;
    if (auto setting = parse_emotion_mark(it->name)) return *setting;
  }
  return server;
}

animation::Pose ExpressionLayer::apply(const animation::FaceModel& face, animation::Pose pose,
                                       const UtteranceTimeline* timeline, SampleIndex position, EmotionSetting server) {
  using animation::PoseParam;
  const EmotionSetting e = emotion(timeline, position, server);
  pose = face.with_expression(pose, e.expression, e.intensity);
  pose[PoseParam::brow_raise] = std::min(1.0, pose[PoseParam::brow_raise] + question_brows(face.tunables(), timeline, position));
  return pose;
}

}  // namespace avspeech
