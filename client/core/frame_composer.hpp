#pragma once
// What one frame shows, from what is heard at the instant it will be seen: the utterance and
// audio position, the phoneme, viseme and word there, and the face's pose. A pure function
// of that instant, shared by the window, snapshots and offline rendering.
#include "client/core/expression_layer.hpp"
#include "client/core/display_model.hpp"
#include "common/animation/motion_model.hpp"

namespace avspeech {

struct Frame {
  UtteranceId utterance = 0;
  SampleIndex position = 0;
  PlaybackState state = PlaybackState::stopped;
  // These point into the timeline the frame was composed from (a SpeechView's, which keeps
  // it unchanged while it lives).
  const UtteranceTimeline* timeline = nullptr;
  const PhonemeSegment* phoneme = nullptr;
  Viseme viseme = Viseme::sil;
  const WordSegment* word = nullptr;
  animation::Pose pose;
};

class FrameComposer {
 public:
  FrameComposer(const animation::MotionModel& motion, const ExpressionLayer& expression)
      : motion_(motion), expression_(expression) {}

  // `view` is for the instant the frame will be seen; `local_seconds` drives blinking.
  Frame compose(const SpeechView& view, double local_seconds) const;
  // The frame for a given audio position of a timeline (fractional samples: the mouth moves
  // continuously between samples), as it is while playing.
  Frame compose_at(const UtteranceTimeline* timeline, double position, EmotionSetting emotion,
                   double local_seconds) const;

 private:
  const animation::MotionModel& motion_;
  const ExpressionLayer& expression_;
};

}  // namespace avspeech
