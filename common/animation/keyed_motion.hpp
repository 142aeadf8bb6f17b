#pragma once
// `linear` and `cosine`: interpolation between successive viseme targets, keyed as in the
// patent's example: a shape's target is reached when its sound ends (at most
// max_transition after it starts), so between 0 and 58 ms the face moves from rest to F and
// between 58 and 167 ms from F to RR. Cosine uses s' = s0 + (s - s0)(1 - cos pi t)/2.
// The rules (minimum duration, anticipation, PP/FF) apply.
#include "common/animation/motion_model.hpp"

namespace avspeech::animation {

class KeyedMotion final : public MotionModel {
 public:
  enum class Ease { linear, cosine };
  KeyedMotion(FaceModel face, Ease ease) : MotionModel(std::move(face)), ease_(ease) {}
  std::string_view name() const override { return ease_ == Ease::linear ? "linear" : "cosine"; }

 protected:
  Pose speech_pose(const UtteranceTimeline& timeline, double seconds) const override;

 private:
  Ease ease_;
};

}  // namespace avspeech::animation
