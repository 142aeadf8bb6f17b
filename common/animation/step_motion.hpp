#pragma once
// `step`: the viseme of the phoneme being heard, as in the patent's cartoon mode. No
// blending and no rules: at 30 ms of the patent's example the face shows F, from 58 ms RR.
#include "common/animation/motion_model.hpp"

namespace avspeech::animation {

class StepMotion final : public MotionModel {
 public:
  using MotionModel::MotionModel;
  std::string_view name() const override { return "step"; }

 protected:
  Pose speech_pose(const UtteranceTimeline& timeline, double seconds) const override;
};

}  // namespace avspeech::animation
