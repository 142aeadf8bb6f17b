#pragma once
// The animation rules, in pipeline order (each reads a shape's neighbours only, so a bounded
// neighbourhood of the timeline gives the same answer as the whole of it):
//   1. closure lead: a stop's shape starts before its release (eSpeak's stop events mark
//      the release), taking a share of the preceding phoneme; its own shape ends shortly
//      after the release, giving the rest of its time to what follows;
//   2. minimum duration: a shape shorter than the visible minimum borrows time from
//      neighbours that have more than the minimum;
//   3. anticipation: every shape shows a little before its sound;
// and after the motion model has blended the targets, the hard rules:
//   4. bilabials (PP) close fully for at least min_closure; f/v (FF) tuck the lower lip fully.
#include "common/animation/face_model.hpp"
#include "common/animation/pose.hpp"
#include "common/animation/shape_schedule.hpp"

namespace avspeech::animation {

void apply_closure_lead(ShapeSchedule& schedule, const MotionTunables& tunables);
void apply_min_duration(ShapeSchedule& schedule, const MotionTunables& tunables);
void apply_anticipation(ShapeSchedule& schedule, double lead_seconds);

// The most any rule above moves a shape boundary, in seconds.
double max_boundary_shift(const MotionTunables& tunables);

// Steps 1-3 on the shapes around t: everything a model needs to look `back` seconds before
// and `ahead` seconds after t, exactly as if the whole timeline had been processed.
ShapeSchedule rough_schedule(const UtteranceTimeline* timeline, double t, double back, double ahead,
                             const MotionTunables& tunables);

// Step 4: closure and tuck weights at t (0..1), and the pose with them enforced.
struct HardRuleWeights {
  double closure = 0;
  double tuck = 0;
};
HardRuleWeights hard_rule_weights(const ShapeSchedule& schedule, double t, const MotionTunables& tunables);
void apply_hard_rules(Pose& pose, const ShapeSchedule& schedule, double t, const MotionTunables& tunables);
// How far from a PP/FF shape the hard rules act, in seconds.
double hard_rule_reach(const MotionTunables& tunables);

}  // namespace avspeech::animation
