#pragma once
// `coarticulation` (the default): Cohen-Massaro dominance blending. Each shape s pulls each
// parameter p towards its target T_sp with dominance D_sp(t); the pose is
//   F_p(t) = sum_s D_sp(t) T_sp / sum_s D_sp(t).
// D is alpha (the face's lip or jaw dominance of the viseme) inside the shape and decays
// outside it as alpha k(d / reach), d the distance to the shape, with the kernel
//   k(x) = (exp(-x^c) - exp(-X^c)) / (1 - exp(-X^c)) for x < X, else 0
// (c = dominance_exponent, X = dominance_cutoff): the Cohen-Massaro exp(-theta |tau|^c) with
// theta = reach^-c, brought smoothly to exactly zero so that only nearby shapes count and the
// face is exactly at rest away from speech. The lips of rounded visemes (ou oh CH RR) reach
// further ahead (rounding_reach: anticipatory rounding). Rest (sil) has a small alpha as a
// neighbour but takes over inside a pause the deeper one is into it: the rest floor, growing
// smoothly from the pause's edges.
// The rules (minimum duration, anticipation, PP/FF) apply.
#include "common/animation/motion_model.hpp"

namespace avspeech::animation {

class CoarticulationMotion final : public MotionModel {
 public:
  using MotionModel::MotionModel;
  std::string_view name() const override { return "coarticulation"; }

 protected:
  Pose speech_pose(const UtteranceTimeline& timeline, double seconds) const override;
};

}  // namespace avspeech::animation
