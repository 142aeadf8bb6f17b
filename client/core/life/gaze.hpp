#pragma once
// Where the eyes look, in the world (degrees from straight ahead; the face's own left and
// up positive). They hold fixations near what the face attends to and jump between them in
// saccades; as the face starts to speak they look away, and back at the viewer before it
// ends (Kendon 1967). The eyes' angles in the head are this less the head's own (the
// vestibulo-ocular reflex: the gaze holds while the head moves).
#include "client/core/life/life_moment.hpp"
#include "common/animation/face_model.hpp"

namespace avspeech::life {

struct Gaze {
  double yaw_deg = 0, pitch_deg = 0;
};

// `viewer`: where the person looked at is (the look request's direction; straight ahead by default).
Gaze gaze(const animation::MotionTunables& tunables, const LifeMoment& moment, Gaze viewer = {});

// The saccades' times on the server's clock: the n-th fixation of the schedule starts here.
double fixation_start(const animation::MotionTunables& tunables, std::uint64_t seed, std::int64_t n);

}  // namespace avspeech::life
