#pragma once
// The animation rules, in pipeline order (each reads a shape's neighbours only, so a bounded
// neighbourhood of the timeline gives the same answer as the whole of it). The timeline's
// boundaries lie where the sound changes (a stop's closure is a span of its own), so the
// rules only shape the motion and never move a sound:
//   1. minimum duration: a shape shorter than the visible minimum borrows time from
//      neighbours that have more than the minimum (its shape, not its sound);
//   2. anticipation: every shape shows a little before its sound;
// and after the motion model has blended the targets, the hard rules, on the sound spans:
//   3. bilabials (PP: p b closures, m) shut the lips, and only while their sound lasts: the
//      lips shut fully within closure_ramp after the sound stops (or the murmur starts) and
//      open over release_ramp ending where it ends; outside a bilabial no model closes the
//      lips more than open_lip_closure, so they are never shut while a vowel sounds;
//   4. f/v (FF) tuck the lower lip fully.
#include "common/animation/face_model.hpp"
#include "common/animation/pose.hpp"
#include "common/animation/shape_schedule.hpp"

namespace avspeech::animation {

void apply_min_duration(ShapeSchedule& schedule, const MotionTunables& tunables);
void apply_anticipation(ShapeSchedule& schedule, double lead_seconds);

// The most any rule above moves a shape boundary, in seconds.
double max_boundary_shift(const MotionTunables& tunables);

// Steps 1-2 on the shapes around t: everything a model needs to look `back` seconds before
// and `ahead` seconds after t, exactly as if the whole timeline had been processed.
ShapeSchedule rough_schedule(const UtteranceTimeline* timeline, double t, double back, double ahead,
                             const MotionTunables& tunables);

// Steps 3-4: closure and tuck weights at t (0..1), and the pose with them enforced.
struct HardRuleWeights {
  double closure = 0;
  double tuck = 0;
};
HardRuleWeights hard_rule_weights(const ShapeSchedule& schedule, double t, const MotionTunables& tunables);
void apply_hard_rules(Pose& pose, const ShapeSchedule& schedule, double t, const MotionTunables& tunables);
// How far from a PP/FF shape the hard rules act, in seconds.
double hard_rule_reach(const MotionTunables& tunables);

}  // namespace avspeech::animation
