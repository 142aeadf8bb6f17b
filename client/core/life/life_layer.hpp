#pragma once
// The face's life on top of its speech and expression: the head's motion, the gaze and the
// blinks, as the pose's head_*, gaze_* and blink parameters. Still (`--still`): the head and
// eyes keep straight ahead and blinks come on the rest schedule alone, as the face was before
// it had a life.
#include "client/core/life/gaze.hpp"
#include "client/core/life/head_motion.hpp"
#include "client/core/life/life_moment.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::life {

// The pose with the head straight and still (the eyes as they were): for lip reading, where a
// moving head would move the mouth a viewer is watching.
animation::Pose steadied(animation::Pose pose);

class LifeLayer {
 public:
  explicit LifeLayer(bool still = false) : still_(still) {}

  // `viewer`: where the person looked at is.
  animation::Pose apply(const animation::MotionTunables& tunables, animation::Pose pose, const LifeMoment& moment,
                        Gaze viewer = {}) const;

 private:
  bool still_;
};

}  // namespace avspeech::life
