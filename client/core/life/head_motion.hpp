#pragma once
// The head's motion from the voice and the timeline (after the human measures in
// data/faces/default.json's note): it rises and falls with the pitch, nods on pitch accents,
// rises and tilts on questions, settles at a statement's end, turns a little with each new
// phrase, lifts as it breathes in, and drifts slowly at all times. A pure function of the
// moment, so a late frame is still right and every display agrees.
#include "client/core/life/life_moment.hpp"
#include "common/animation/face_model.hpp"

namespace avspeech::life {

struct HeadPose {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  double rise = 0;  // face units, up
};

HeadPose head_motion(const animation::MotionTunables& tunables, const LifeMoment& moment);

// The parts, for tests and the benchmark: each is 0 away from what causes it.
double pitch_following_voice(const animation::MotionTunables& tunables, const UtteranceTimeline& t, double position);
double nods(const animation::MotionTunables& tunables, const UtteranceTimeline& t, double position);
double settle(const animation::MotionTunables& tunables, const UtteranceTimeline& t, double position);
double phrase_yaw(const animation::MotionTunables& tunables, const LifeMoment& moment);
// The gestures SSML marks ask for: <mark name="nod"/> (pitch) and <mark name="shake"/> (yaw).
struct Gesture {
  double pitch_deg = 0, yaw_deg = 0;
};
Gesture gestures(const animation::MotionTunables& tunables, const UtteranceTimeline& t, double position);
// 0..1: how far breathing in has lifted the head.
double breath(const animation::MotionTunables& tunables, const LifeMoment& moment);

}  // namespace avspeech::life
