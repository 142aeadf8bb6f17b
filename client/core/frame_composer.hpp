#pragma once
// What one frame shows, from what is heard at the instant it will be seen: the utterance and
// audio position, the phoneme, viseme and word there, and the face's pose. A pure function
// of that instant, shared by the window, snapshots and offline rendering.
#include "client/core/display_model.hpp"
#include "client/core/expression_layer.hpp"
#include "client/core/life/life_layer.hpp"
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

// The clock the face's life runs on: the server's (every display of it agrees), or the
// display's own until it has estimated the server's; and the server's life seed.
struct LifeClock {
  LifeClock(double at_seconds = 0, std::uint64_t life_seed = 0) : seconds(at_seconds), seed(life_seed) {}  // NOLINT: a time is a clock
  double seconds;
  std::uint64_t seed;
};

class FrameComposer {
 public:
  explicit FrameComposer(const animation::MotionModel& motion, life::LifeLayer life = life::LifeLayer{})
      : motion_(motion), life_(life) {}

  // `view` is for the instant the frame will be seen; `local_seconds` (the display's own
  // clock) runs the face's life until the view has the server's clock.
  Frame compose(const SpeechView& view, double local_seconds) const;
  // The frame for a given audio position of a timeline (fractional samples: the mouth moves
  // continuously between samples), as it is while playing.
  Frame compose_at(const UtteranceTimeline* timeline, double position, EmotionSetting emotion, LifeClock clock,
                   life::Gaze viewer = {}) const;

 private:
  const animation::MotionModel& motion_;
  life::LifeLayer life_;
};

}  // namespace avspeech
