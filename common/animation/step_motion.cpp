#include "common/animation/step_motion.hpp"

#include <cmath>

namespace avspeech::animation {

Pose StepMotion::speech_pose(const UtteranceTimeline& timeline, double seconds) const {
  const auto sample = static_cast<SampleIndex>(std::floor(seconds * timeline.sample_rate()));
  return face().viseme_pose(timeline.viseme_at(sample));
}

}  // namespace avspeech::animation
