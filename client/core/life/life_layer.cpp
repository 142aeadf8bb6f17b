#include "client/core/life/life_layer.hpp"

#include <algorithm>

#include "client/core/life/blinks.hpp"

namespace avspeech::life {

animation::Pose steadied(animation::Pose pose) {
  using animation::PoseParam;
  for (const auto p : {PoseParam::head_yaw, PoseParam::head_pitch, PoseParam::head_roll, PoseParam::head_rise}) pose[p] = 0;
  return pose;
}

animation::Pose LifeLayer::apply(const animation::MotionTunables& k, animation::Pose pose, const LifeMoment& m,
                                 Gaze viewer) const {
  using animation::PoseParam;
  pose[PoseParam::blink] = std::max(pose[PoseParam::blink], blink(k, m, !still_));
  if (still_) return pose;
  HeadPose head = head_motion(k, m);
  // The head turns part of the way towards where the face is told to look; the eyes the rest.
  head.yaw_deg += k.look_head_share * viewer.yaw_deg;
  head.pitch_deg += k.look_head_share * viewer.pitch_deg;
  const Gaze eyes = gaze(k, m, viewer);
  pose[PoseParam::head_yaw] += head.yaw_deg / animation::kHeadYawRangeDeg;
  pose[PoseParam::head_pitch] += head.pitch_deg / animation::kHeadPitchRangeDeg;
  pose[PoseParam::head_roll] += head.roll_deg / animation::kHeadRollRangeDeg;
  pose[PoseParam::head_rise] += head.rise / animation::kHeadRiseRange;
  // The eyes in the head: the gaze less the head's turn, so that it holds while the head moves.
  pose[PoseParam::gaze_yaw] += (eyes.yaw_deg - head.yaw_deg) / animation::kGazeYawRangeDeg;
  pose[PoseParam::gaze_pitch] += (eyes.pitch_deg - head.pitch_deg) / animation::kGazePitchRangeDeg;
  return pose.clamped();
}

}  // namespace avspeech::life
