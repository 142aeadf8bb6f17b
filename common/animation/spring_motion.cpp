#include "common/animation/spring_motion.hpp"

#include <algorithm>
#include <cmath>

#include "common/animation/articulation_rules.hpp"

namespace avspeech::animation {

Pose SpringMotion::speech_pose(const UtteranceTimeline& timeline, double t) const {
  const MotionTunables& tun = face().tunables();
  const double slowest = std::min(tun.lip_spring_omega, tun.jaw_spring_omega);
  const double horizon = kSettled / slowest;
  const double lead = tun.spring_lead / slowest;
  const ShapeSchedule s = rough_schedule(&timeline, t, horizon, lead + hard_rule_reach(tun), tun);

  Pose pose;
  for (ParamGroup group : {ParamGroup::lips, ParamGroup::jaw}) {
    const double omega = tun.spring_omega(group);
    const double shifted = t + tun.spring_lead / omega;  // the target as seen lead earlier
    const double oldest = shifted - kSettled / omega;
    // The settled target before the horizon, then the jumps since.
    std::size_t k = s.index_at(oldest);
    Pose x = face().viseme_pose(s.shapes[k].viseme);
    for (++k; k < s.shapes.size() && s.shapes[k].start <= shifted; ++k) {
      const double tau = shifted - s.shapes[k].start;
      const double settled = 1 - (1 + omega * tau) * std::exp(-omega * tau);
      const Pose& before = face().viseme_pose(s.shapes[k - 1].viseme);
      const Pose& after = face().viseme_pose(s.shapes[k].viseme);
      for (PoseParam p : all_params())
        if (param_group(p) == group) x[p] += (after[p] - before[p]) * settled;
    }
    for (PoseParam p : all_params())
      if (param_group(p) == group) pose[p] = x[p];
  }
  apply_hard_rules(pose, s, t, tun);
  return pose;
}

}  // namespace avspeech::animation
