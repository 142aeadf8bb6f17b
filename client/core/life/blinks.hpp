#pragma once
// Where blinks fall. At rest, one in each of the face's blink intervals on the server's
// clock, at a moment the seed chooses. While speaking, in pauses, as people blink (at
// pauses and phrase ends, never in the middle of a stressed vowel): in a share of the pauses
// long enough, chosen by the seed and the pause. The lid closes faster than it opens.
#include "client/core/life/life_moment.hpp"
#include "common/animation/face_model.hpp"

namespace avspeech::life {

// 0 open .. 1 closed, `u` (0..1) into a blink.
double lid_closure(const animation::MotionTunables& tunables, double u);

// The rest schedule alone, at `seconds` on the server's clock: blinks starting at or after
// `not_before` are left out (speech has taken over).
double rest_blink(const animation::MotionTunables& tunables, std::uint64_t seed, double seconds,
                  double not_before = 1e300);
// The blink at the moment: in pauses while speaking (with `in_pauses`), else the rest schedule.
double blink(const animation::MotionTunables& tunables, const LifeMoment& moment, bool in_pauses);

}  // namespace avspeech::life
