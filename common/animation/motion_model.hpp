#pragma once
// Mouth motion, selectable by name. Every model is a pure function of (timeline, audio
// position): no per-frame state, so a late frame lands on exactly the pose an on-time frame
// would have shown, whatever frames came before.
//
// Per frame a display does:
//   const Pose pose = model->evaluate(timeline_or_null, audio_position);
//   draw(face.with_expression(pose, expression, intensity));
#include <array>
#include <memory>
#include <string_view>

#include "common/animation/face_model.hpp"
#include "common/animation/pose.hpp"
#include "common/timeline.hpp"

namespace avspeech::animation {

class MotionModel {
 public:
  explicit MotionModel(FaceModel face) : face_(std::move(face)) {}
  virtual ~MotionModel() = default;
  MotionModel(const MotionModel&) = delete;
  MotionModel& operator=(const MotionModel&) = delete;

  virtual std::string_view name() const = 0;

  // The pose at `position` (samples at the timeline's rate). nullptr: no utterance, the face
  // at rest. Blink and brows stay at the rest pose's values: they belong to expression.
  Pose evaluate(const UtteranceTimeline* timeline, SampleIndex position) const;
  // The same at a position in seconds (the mouth is continuous between samples).
  Pose evaluate_at(const UtteranceTimeline* timeline, double seconds) const;

  const FaceModel& face() const { return face_; }

 protected:
  // Only called with a timeline that has visemes.
  virtual Pose speech_pose(const UtteranceTimeline& timeline, double seconds) const = 0;

 private:
  FaceModel face_;
};

inline constexpr std::string_view kDefaultMotionModel = "coarticulation";
inline constexpr std::array<std::string_view, 5> kMotionModelNames = {"step", "linear", "cosine", "spring",
                                                                      "coarticulation"};

// Throws std::invalid_argument naming the known models when `name` is not one of them.
std::unique_ptr<MotionModel> make_motion_model(std::string_view name, FaceModel face);

}  // namespace avspeech::animation
