#include "common/animation/motion_model.hpp"

#include <stdexcept>
#include <string>

#include "common/animation/coarticulation_motion.hpp"
#include "common/animation/keyed_motion.hpp"
#include "common/animation/spring_motion.hpp"
#include "common/animation/step_motion.hpp"

namespace avspeech::animation {

Pose MotionModel::evaluate(const UtteranceTimeline* timeline, SampleIndex position) const {
  if (timeline == nullptr) return face_.rest();
  return evaluate_at(timeline, static_cast<double>(position) / timeline->sample_rate());
}

Pose MotionModel::evaluate_at(const UtteranceTimeline* timeline, double seconds) const {
  if (timeline == nullptr || timeline->visemes().empty()) return face_.rest();
  Pose pose = speech_pose(*timeline, seconds);
  for (PoseParam p : all_params())
    if (param_group(p) == ParamGroup::face) pose[p] = face_.rest()[p];
  return pose.clamped();
}

std::unique_ptr<MotionModel> make_motion_model(std::string_view name, FaceModel face) {
  if (name == "step") return std::make_unique<StepMotion>(std::move(face));
  if (name == "linear") return std::make_unique<KeyedMotion>(std::move(face), KeyedMotion::Ease::linear);
  if (name == "cosine") return std::make_unique<KeyedMotion>(std::move(face), KeyedMotion::Ease::cosine);
  if (name == "spring") return std::make_unique<SpringMotion>(std::move(face));
  if (name == "coarticulation") return std::make_unique<CoarticulationMotion>(std::move(face));
  std::string known;
  for (auto n : kMotionModelNames) known += (known.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown motion model \"" + std::string(name) + "\" (known: " + known + ")");
}

}  // namespace avspeech::animation
