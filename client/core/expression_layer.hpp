#pragma once
// The face's expression around the mouth: brows raised on questions, and the emotion,
// blended onto the speech pose (the head, gaze and blinks are the face's life, life/). Pure
// functions of the audio position, like the mouth, so a late frame is still a correct frame.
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
  // 0..1: how far into the question being spoken at `position` the face is: rising over
  // `ramp` seconds from the sentence's start, falling over as long before its end.
  static double question_envelope(double ramp, const UtteranceTimeline* timeline, SampleIndex position);
  // 0..the face's question_brow_raise: how far the brows are raised for the question being
  // spoken at `position`.
  static double question_brows(const animation::MotionTunables& tunables, const UtteranceTimeline* timeline,
                               SampleIndex position);
  // The emotion in effect: the latest emotion mark before `position`, else `server`.
  static EmotionSetting emotion(const UtteranceTimeline* timeline, SampleIndex position, EmotionSetting server);

  static animation::Pose apply(const animation::FaceModel& face, animation::Pose speech,
                               const UtteranceTimeline* timeline, SampleIndex position, EmotionSetting server);
};

}  // namespace avspeech
