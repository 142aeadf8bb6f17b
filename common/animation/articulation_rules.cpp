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

double max_boundary_shift(const MotionTunables& t) { return t.min_shape + t.anticipation; }

ShapeSchedule rough_schedule(const UtteranceTimeline* timeline, double time, double back, double ahead,
                             const MotionTunables& t) {
  const double shift = max_boundary_shift(t);
  ShapeSchedule s = gather_shapes(timeline, time - back - shift, time + ahead + shift, kMarginSegments);
  apply_min_duration(s, t);
  apply_anticipation(s, t.anticipation);
  return s;
}

double hard_rule_reach(const MotionTunables& t) { return t.closure_ramp + t.release_ramp; }

namespace {

// A bilabial's weight at `time` over its sound [from, to): 0 outside it; inside, shut fully
// one closure ramp after it starts until one release ramp before it ends. A short sound
// (eSpeak NG's b closures can be 9 ms) shrinks both ramps so that the lips stay fully shut
// for at least half of it, which a frame every 5 ms still sees.
double closure_weight(double from, double to, double time, const MotionTunables& t) {
  if (time <= from || time >= to) return 0;
  double in = t.closure_ramp, out = t.release_ramp;
  if (in + out > (to - from) / 2) {
    const double k = (to - from) / 2 / (in + out);
    in *= k;
    out *= k;
  }
  if (time < from + in) return cosine_ease((time - from) / in);
  if (time > to - out) return cosine_ease((to - time) / out);
  return 1;
}

// f/v: fully tucked from one ramp after the shape starts (or min_shape before it ends,
// whichever is earlier) until it ends, easing in before and out after.
double tuck_weight(const Shape& s, double time, const MotionTunables& t) {
  const double hold_end = s.end;
  const double hold_start = std::max(s.start, std::min(s.start + t.closure_ramp, s.end - t.min_shape));
  if (time >= hold_start && time <= hold_end) return 1;
  if (t.closure_ramp <= 0) return 0;
  if (time < hold_start) return cosine_ease(1 - (hold_start - time) / t.closure_ramp);
  return cosine_ease(1 - (time - hold_end) / t.closure_ramp);
}

}  // namespace

HardRuleWeights hard_rule_weights(const ShapeSchedule& schedule, double time, const MotionTunables& t) {
  HardRuleWeights w;
  const double reach = std::max(hard_rule_reach(t), t.closure_ramp + t.min_shape);
  const double moved = max_boundary_shift(t);  // shapes are found by where they show, the rules act on their sound
  const auto [first, last] = schedule.range(time - reach - moved, time + reach + moved);
  const auto& shapes = schedule.shapes;
  for (std::size_t i = first; i < last; ++i) {
    const Shape& s = shapes[i];
    if (s.viseme == Viseme::FF) w.tuck = std::max(w.tuck, tuck_weight(s, time, t));
    if (s.viseme != Viseme::PP) continue;
    // Bilabials that follow each other (a p's closure and an m) are one closure of the lips.
    if (i > 0 && shapes[i - 1].viseme == Viseme::PP && shapes[i - 1].sound_end == s.sound_start && i > first) continue;
    std::size_t a = i, b = i;
    while (a > 0 && shapes[a - 1].viseme == Viseme::PP && shapes[a - 1].sound_end == shapes[a].sound_start) --a;
    while (b + 1 < shapes.size() && shapes[b + 1].viseme == Viseme::PP && shapes[b + 1].sound_start == shapes[b].sound_end) ++b;
    w.closure = std::max(w.closure, closure_weight(shapes[a].sound_start, shapes[b].sound_end, time, t));
  }
  return w;
}

void apply_hard_rules(Pose& pose, const ShapeSchedule& schedule, double time, const MotionTunables& t) {
  const HardRuleWeights w = hard_rule_weights(schedule, time, t);
  // Only a bilabial shuts the lips: the models' own closure (anticipation, carry-over, an
  // interpolation still leaving a PP target) is held below open_lip_closure.
  double& closure = pose[PoseParam::lip_closure];
  closure = w.closure + (1 - w.closure) * std::min(closure, t.open_lip_closure);
  pose[PoseParam::lower_lip_tuck] *= 1 - w.closure;
  if (w.tuck > 0) {
    pose[PoseParam::lower_lip_tuck] += (1 - pose[PoseParam::lower_lip_tuck]) * w.tuck;
    closure *= 1 - w.tuck;
  }
}

}  // namespace avspeech::animation
