#include "common/animation/coarticulation_motion.hpp"

#include <algorithm>
#include <cmath>

#include "common/animation/articulation_rules.hpp"

namespace avspeech::animation {
namespace {

bool rounded(Viseme v) { return v == Viseme::ou || v == Viseme::oh || v == Viseme::CH || v == Viseme::RR; }

struct Kernel {
  double c;
  double cutoff;
  double floor;  // exp(-cutoff^c)
  Kernel(double exponent, double x_max) : c(exponent), cutoff(x_max), floor(std::exp(-std::pow(x_max, exponent))) {}
  double operator()(double x) const {
    if (x >= cutoff) return 0;
    return (std::exp(-std::pow(x, c)) - floor) / (1 - floor);
  }
};

}  // namespace

Pose CoarticulationMotion::speech_pose(const UtteranceTimeline& timeline, double t) const {
  const MotionTunables& tun = face().tunables();
  const Kernel kernel(tun.dominance_exponent, tun.dominance_cutoff);
  const double carry = tun.dominance_cutoff * tun.coarticulation_reach;
  const double ahead = tun.dominance_cutoff * std::max(tun.coarticulation_reach, tun.rounding_reach);
  const ShapeSchedule s = rough_schedule(&timeline, t, carry + hard_rule_reach(tun), ahead + hard_rule_reach(tun), tun);
  // Shapes that start up to `ahead` after t or end up to `carry` before it.
  const auto [first, last] = s.range(t - carry, t + ahead);

  std::array<double, 2> total{};  // lips, jaw
  Pose sum;
  for (std::size_t i = first; i < last; ++i) {
    const Shape& shape = s.shapes[i];
    const Dominance& alpha = face().dominance(shape.viseme);
    const Pose& target = face().viseme_pose(shape.viseme);
    for (ParamGroup group : {ParamGroup::lips, ParamGroup::jaw}) {
      const double a = alpha.of(group);
      double d = 0;
      if (t < shape.start) {
        const bool round = group == ParamGroup::lips && rounded(shape.viseme);
        d = a * kernel((shape.start - t) / (round ? tun.rounding_reach : tun.coarticulation_reach));
      } else if (t > shape.end) {
        d = a * kernel((t - shape.end) / tun.coarticulation_reach);
      } else if (shape.viseme == Viseme::sil) {
        // The rest floor: weak at a pause's edges, in full command inside it. It grows as
        // the square of (1 - kernel), which starts flat: growing as (1 - kernel) itself, its
        // slope jumped from alpha/reach outside the pause to (1 - alpha)/reach inside, a
        // kink in every blended parameter where the pause's shape starts (lip spread at the
        // end of "cheese", ~25 ms before the pause: the pause shape shows 20 ms early).
        const double depth = std::min(t - shape.start, shape.end - t);
        const double grown = 1 - kernel(depth / tun.coarticulation_reach);
        d = a + (1 - a) * grown * grown;
      } else {
        d = a;
      }
      if (d <= 0) continue;
      total[group == ParamGroup::jaw ? 1 : 0] += d;
      for (PoseParam p : all_params())
        if (param_group(p) == group) sum[p] += d * target[p];
    }
  }
  Pose pose = face().rest();
  for (PoseParam p : all_params()) {
    const ParamGroup g = param_group(p);
    if (g == ParamGroup::face) continue;
    const double w = total[g == ParamGroup::jaw ? 1 : 0];
    if (w > 0) pose[p] = sum[p] / w;
  }
  apply_hard_rules(pose, s, t, tun);
  return pose;
}

}  // namespace avspeech::animation
