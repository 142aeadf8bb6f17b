#pragma once
// Everything on the face that is not the mouth: blinking, brows raised on questions, and
// the emotion, blended onto the speech pose. Pure functions of time and audio position,
// like the mouth, so a late frame is still a correct frame.
//
// The timeline can set the emotion with an SSML mark: <mark name="emotion:happy"/> or
// <mark name="emotion:happy:60"/> (intensity in percent, default 100) holds from that
// point of the utterance on, over what SetExpression said.
#include <cstdint>
#include <optional>
#include <string_view>

#include "common/animation/face_model.hpp"
#include "common/timeline.hpp"

namespace avspeech {

// "emotion:happy:60" -> happy, 0.6; nullopt for other marks.
std::optional<EmotionSetting> parse_emotion_mark(std::string_view name);

class ExpressionLayer {
 public:
  explicit ExpressionLayer(std::uint64_t seed = 0x5eed) : seed_(seed) {}

  // 0 open .. 1 closed: one blink in each of the face's blink intervals, at a moment of it
  // that the seed and the interval's number choose (the face file says how long and how often).
  double blink(const animation::MotionTunables& tunables, double local_seconds) const;
  // 0..the face's question_brow_raise: how far the brows are raised for the question being
  // spoken at `position`.
  static double question_brows(const animation::MotionTunables& tunables, const UtteranceTimeline* timeline,
                               SampleIndex position);
  // The emotion in effect: the latest emotion mark before `position`, else `server`.
  static EmotionSetting emotion(const UtteranceTimeline* timeline, SampleIndex position, EmotionSetting server);

  animation::Pose apply(const animation::FaceModel& face, animation::Pose speech, const UtteranceTimeline* timeline,
                        SampleIndex position, double local_seconds, EmotionSetting server) const;

 private:
  std::uint64_t seed_;
};

}  // namespace avspeech
