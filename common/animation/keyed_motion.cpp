#include "common/animation/keyed_motion.hpp"

#include <algorithm>

#include "common/animation/articulation_rules.hpp"

namespace avspeech::animation {

Pose KeyedMotion::speech_pose(const UtteranceTimeline& timeline, double t) const {
  const MotionTunables& tun = face().tunables();
  const ShapeSchedule s = rough_schedule(&timeline, t, tun.max_transition + hard_rule_reach(tun), hard_rule_reach(tun), tun);
  const std::size_t k = s.index_at(t);
  const Shape& shape = s.shapes[k];
  const Pose& target = face().viseme_pose(shape.viseme);
  const Pose& from = k == 0 ? target : face().viseme_pose(s.shapes[k - 1].viseme);
  const double span = std::min(shape.duration(), tun.max_transition);
  const double u = span > 0 ? std::clamp((t - shape.start) / span, 0.0, 1.0) : 1.0;
  Pose pose = ease_ == Ease::linear ? lerp(from, target, u) : cosine_blend(from, target, u);
  apply_hard_rules(pose, s, t, tun);
  return pose;
}

}  // namespace avspeech::animation
