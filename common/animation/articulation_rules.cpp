#include "common/animation/articulation_rules.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace avspeech::animation {
namespace {

// Margin of timeline segments read beyond the window: each rule reads one neighbour, and
// three rules are chained.
constexpr std::size_t kMarginSegments = 6;

// Boundaries b[i] = start of shape i (i >= 1), written back after a rule.
void set_boundary(ShapeSchedule& s, std::size_t i, double b) {
  s.shapes[i].start = b;
  s.shapes[i - 1].end = b;
}

}  // namespace

void apply_closure_lead(ShapeSchedule& schedule, const MotionTunables& t) {
  auto& shapes = schedule.shapes;
  if (shapes.size() < 2) return;
  // Every new boundary is computed from the durations as they came, then all are applied.
  std::vector<double> b(shapes.size());
  for (std::size_t i = 1; i < shapes.size(); ++i) b[i] = shapes[i].start;
  for (std::size_t i = 1; i < shapes.size(); ++i) {
    if (!shapes[i].stop) continue;
    const double before = shapes[i - 1].duration();
    const double lead = std::min(std::clamp(t.closure_lead_share * before, t.closure_lead_min, t.closure_lead_max),
                                 0.75 * before);
    b[i] = std::min(b[i], shapes[i].start - lead);
    // The stop's own shape ends shortly after the release; what follows takes the rest.
    if (i + 1 < shapes.size() && shapes[i].duration() > t.stop_release)
      b[i + 1] = std::min(b[i + 1], shapes[i].start + t.stop_release);
  }
  for (std::size_t i = 1; i < shapes.size(); ++i) b[i] = std::max(b[i], i > 1 ? b[i - 1] : b[i]);
  for (std::size_t i = 1; i < shapes.size(); ++i) set_boundary(schedule, i, b[i]);
}

void apply_min_duration(ShapeSchedule& schedule, const MotionTunables& t) {
  auto& shapes = schedule.shapes;
  if (shapes.size() < 2 || t.min_shape <= 0) return;
  constexpr double kLots = std::numeric_limits<double>::max() / 4;
  auto deficit = [&](const Shape& s) { return s.endless() ? 0.0 : std::max(0.0, t.min_shape - s.duration()); };
  // What a shape can give on each side without falling below the minimum itself.
  auto surplus = [&](const Shape& s) { return s.endless() ? kLots : std::max(0.0, s.duration() - t.min_shape) / 2; };
  std::vector<double> b(shapes.size());
  for (std::size_t i = 1; i < shapes.size(); ++i) {
    const Shape& left = shapes[i - 1];
    const Shape& right = shapes[i];
    // Positive: the boundary moves earlier (the right shape grows).
    const double shift = std::clamp(deficit(right) / 2 - deficit(left) / 2, -surplus(right), surplus(left));
    b[i] = right.start - shift;
  }
  for (std::size_t i = 1; i < shapes.size(); ++i) set_boundary(schedule, i, b[i]);
}

void apply_anticipation(ShapeSchedule& schedule, double lead) {
  if (lead == 0) return;
  for (std::size_t i = 1; i < schedule.shapes.size(); ++i) set_boundary(schedule, i, schedule.shapes[i].start - lead);
}

double max_boundary_shift(const MotionTunables& t) {
  return t.closure_lead_max + t.stop_release + t.min_shape + t.anticipation;
}

ShapeSchedule rough_schedule(const UtteranceTimeline* timeline, double time, double back, double ahead,
                             const MotionTunables& t) {
  const double shift = max_boundary_shift(t);
  ShapeSchedule s = gather_shapes(timeline, time - back - shift, time + ahead + shift, kMarginSegments);
  apply_closure_lead(s, t);
  apply_min_duration(s, t);
  apply_anticipation(s, t.anticipation);
  return s;
}

double hard_rule_reach(const MotionTunables& t) { return 2 * t.closure_ramp + t.min_closure; }

HardRuleWeights hard_rule_weights(const ShapeSchedule& schedule, double time, const MotionTunables& t) {
  HardRuleWeights w;
  const double reach = hard_rule_reach(t);
  const auto [first, last] = schedule.range(time - reach, time + reach);
  for (std::size_t i = first; i < last; ++i) {
    const Shape& s = schedule.shapes[i];
    if (s.viseme != Viseme::PP && s.viseme != Viseme::FF) continue;
    // Fully formed from one ramp after the shape starts (or min_closure before it ends,
    // whichever is earlier) until it ends, easing in before and out after.
    const double hold_end = s.end;
    const double hold_start = std::min(s.start + t.closure_ramp, s.end - t.min_closure);
    double weight = 0;
    if (time >= hold_start && time <= hold_end) weight = 1;
    else if (t.closure_ramp > 0 && time < hold_start) weight = cosine_ease(1 - (hold_start - time) / t.closure_ramp);
    else if (t.closure_ramp > 0) weight = cosine_ease(1 - (time - hold_end) / t.closure_ramp);
    double& slot = s.viseme == Viseme::PP ? w.closure : w.tuck;
    slot = std::max(slot, weight);
  }
  return w;
}

void apply_hard_rules(Pose& pose, const ShapeSchedule& schedule, double time, const MotionTunables& t) {
  const HardRuleWeights w = hard_rule_weights(schedule, time, t);
  if (w.closure > 0) {
    pose[PoseParam::lip_closure] += (1 - pose[PoseParam::lip_closure]) * w.closure;
    pose[PoseParam::lower_lip_tuck] *= 1 - w.closure;
  }
  if (w.tuck > 0) {
    pose[PoseParam::lower_lip_tuck] += (1 - pose[PoseParam::lower_lip_tuck]) * w.tuck;
    pose[PoseParam::lip_closure] *= 1 - w.tuck;
  }
}

}  // namespace avspeech::animation
