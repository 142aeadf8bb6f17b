#include "client/core/frame_composer.hpp"

#include <algorithm>
#include <cmath>

#include "common/saturating_time.hpp"

namespace avspeech {
namespace {
// When speech pauses, stalls or stops mid-word, the mouth relaxes to rest over this long
// instead of staying frozen open.
constexpr double kRelaxSeconds = 0.2;
}  // namespace

Frame FrameComposer::compose_at(const UtteranceTimeline* timeline, double position, EmotionSetting emotion,
                                LifeClock clock, life::Gaze viewer) const {
  // From the server's anchor: any int64 position and rate, so any double. Beyond 2^52
  // samples (some 6,000 years of sound) every position is as far outside the timeline as
  // the next; the motion models' arithmetic on it needs the headroom.
  constexpr double kFar = static_cast<double>(SampleIndex{1} << 52);
  position = std::isnan(position) ? 0.0 : std::clamp(position, -kFar, kFar);
  // What is heard is looked up at the sample the position rounds to; the mouth moves on the
  // fractional position itself (one conversion, to the motion models' seconds).
  const SampleIndex sample = saturating_round(position);
  Frame f;
  f.timeline = timeline;
  f.position = sample;
  f.state = PlaybackState::playing;
  if (timeline) {
    f.utterance = timeline->id();
    f.phoneme = timeline->phoneme_at(sample);
    f.viseme = timeline->viseme_at(sample);
    f.word = timeline->word_at(sample);
  }
  const animation::Pose speech =
      timeline ? motion_.evaluate_at(timeline, position / timeline->sample_rate()) : motion_.evaluate(nullptr, 0);
  f.pose = ExpressionLayer::apply(motion_.face(), speech, timeline, sample, emotion);
  const life::LifeMoment moment{clock.seconds, clock.seed, timeline, timeline ? position : 0.0};
  f.pose = life_.apply(motion_.face().tunables(), f.pose, moment, viewer);
  return f;
}

Frame FrameComposer::compose(const SpeechView& view, double local_seconds) const {
  const AudioReading& r = view.reading;
  const LifeClock clock(view.clock_ready ? static_cast<double>(view.server_ns) * 1e-9 : local_seconds, view.life_seed);
  const life::Gaze viewer{view.look.yaw_deg, view.look.pitch_deg};
  Frame f = compose_at(view.timeline.get(), r.position, view.expression, clock, viewer);
  f.state = r.state;
  f.utterance = r.utterance;
  if (r.state == PlaybackState::playing || !view.timeline) return f;
  // Paused, stalled or stopped: ease from the pose of that moment to rest.
  const Frame rest = compose_at(nullptr, 0, view.expression, clock, viewer);
  const double held = static_cast<double>(saturating_sub(view.server_ns, to_ns(r.since))) * 1e-9;
  const double t = std::clamp(held / kRelaxSeconds, 0.0, 1.0);
  f.pose = animation::cosine_blend(f.pose, rest.pose, t);
  if (r.state == PlaybackState::stopped) {
    f.phoneme = nullptr;
    f.viseme = Viseme::sil;
    f.word = nullptr;
  }
  return f;
}

}  // namespace avspeech
