#include "client/core/life/gaze.hpp"

#include <cmath>

#include "client/core/life/seeded.hpp"

namespace avspeech::life {
namespace {

using animation::MotionTunables;

// Where the face attends at server time `t` of an utterance that started at `start` (and
// ends at `end`, once known): away from the viewer at first, the viewer again near the end.
Gaze attended(const MotionTunables& k, const LifeMoment& m, Gaze viewer, double t) {
  if (!m.speaking()) return viewer;
  const double start = m.utterance_start();
  const UtteranceTimeline& tl = *m.timeline;
  const double end = tl.finished() ? start + static_cast<double>(tl.covered_end()) / tl.sample_rate() : 1e300;
  if (t < start || t >= start + k.aversion_length || t >= end - k.gaze_return) return viewer;
  // Mostly sideways, a little up or down: the direction the seed chooses for this utterance.
  const double angle = 0.6 * signed_uniform(m.seed, {kAversionKey, tl.id()});
  const double side = uniform(m.seed, {kAversionKey, tl.id(), 1}) < 0.5 ? -1.0 : 1.0;
  return {viewer.yaw_deg + side * k.aversion * std::cos(angle), viewer.pitch_deg + k.aversion * std::sin(angle)};
}

// The n-th fixation's offset from where the face attends.
Gaze wander(const MotionTunables& k, std::uint64_t seed, std::int64_t n) {
  const auto slot = static_cast<std::uint64_t>(n);
  return {k.gaze_wander * signed_uniform(seed, {kFixationKey, slot, 0}),
          0.6 * k.gaze_wander * signed_uniform(seed, {kFixationKey, slot, 1})};
}

// A step from `a` to `b` at `at`, taken as a saccade.
double saccade(const MotionTunables& k, double a, double b, double at, double t) {
  return a + (b - a) * smoothstep((t - at) / k.saccade_length);
}

}  // namespace

double fixation_start(const MotionTunables& k, std::uint64_t seed, std::int64_t n) {
  return (static_cast<double>(n) + 0.5 * k.gaze_fixation_jitter * signed_uniform(seed, {kFixationTimeKey, static_cast<std::uint64_t>(n)})) *
         k.gaze_fixation;
}

Gaze gaze(const MotionTunables& k, const LifeMoment& m, Gaze viewer) {
  const double t = m.server_seconds;
  if (!std::isfinite(t)) return viewer;
  // The fixation under way: slots of gaze_fixation, each starting up to half a jitter early or late.
  auto n = static_cast<std::int64_t>(std::floor(t / k.gaze_fixation));
  while (fixation_start(k, m.seed, n) > t) --n;
  while (fixation_start(k, m.seed, n + 1) <= t) ++n;
  const double fixed_at = fixation_start(k, m.seed, n);
  const Gaze before = wander(k, m.seed, n - 1), now = wander(k, m.seed, n);
  Gaze offset{saccade(k, before.yaw_deg, now.yaw_deg, fixed_at, t), saccade(k, before.pitch_deg, now.pitch_deg, fixed_at, t)};
  // Where the face attends changes at the utterance's start, the aversion's end and the
  // return: each change a saccade too.
  Gaze base = attended(k, m, viewer, t);
  if (m.speaking()) {
    const double start = m.utterance_start();
    const UtteranceTimeline& tl = *m.timeline;
    const double changes[] = {start, start + k.aversion_length,
                              tl.finished() ? start + static_cast<double>(tl.covered_end()) / tl.sample_rate() - k.gaze_return
                                            : 1e300};
    for (const double at : changes)
      if (t >= at && t < at + k.saccade_length) {
        const Gaze was = attended(k, m, viewer, at - 1e-6);
        base = {saccade(k, was.yaw_deg, base.yaw_deg, at, t), saccade(k, was.pitch_deg, base.pitch_deg, at, t)};
      }
  }
  return {base.yaw_deg + offset.yaw_deg, base.pitch_deg + offset.pitch_deg};
}

}  // namespace avspeech::life
