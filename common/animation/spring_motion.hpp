#pragma once
// `spring`: each parameter follows the piecewise-constant sequence of (rule-adjusted) viseme
// targets through a critically damped Hookean spring, m x'' = k (target - x) - gamma x' with
// gamma = 2 sqrt(k m), omega = sqrt(k/m) (lips and jaw separately). The response is
// evaluated in closed form, by superposing the step responses of the target's jumps:
//   x(t) = target(t) - sum_k jump_k (1 + omega tau_k) exp(-omega tau_k),  tau_k = t - t_k > 0,
// so it is exact, independent of frame rate, and a pure function of the audio position.
// Jumps older than kSettled/omega (residual < 1e-5) count as settled. Targets are moved
// spring_lead/omega earlier to cancel the spring's lag.
#include "common/animation/motion_model.hpp"

namespace avspeech::animation {

class SpringMotion final : public MotionModel {
 public:
  using MotionModel::MotionModel;
  std::string_view name() const override { return "spring"; }
  static constexpr double kSettled = 14.0;  // (1 + 14) e^-14 = 1.2e-5

 protected:
  Pose speech_pose(const UtteranceTimeline& timeline, double seconds) const override;
};

}  // namespace avspeech::animation
