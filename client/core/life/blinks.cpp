#include "client/core/life/blinks.hpp"

#include <algorithm>
#include <cmath>

#include "client/core/life/seeded.hpp"

namespace avspeech::life {

double lid_closure(const animation::MotionTunables& k, double u) {
  constexpr double kQuarterTurn = 1.5707963267948966;
  if (u <= 0 || u >= 1) return 0;
  const double c = k.blink_close_share;
  return u < c ? std::sin(kQuarterTurn * u / c) : std::cos(kQuarterTurn * (u - c) / (1 - c));
}

double rest_blink(const animation::MotionTunables& k, std::uint64_t seed, double t, double not_before) {
  if (!std::isfinite(t)) return 0;
  const auto slot = static_cast<std::int64_t>(std::floor(t / k.blink_interval));
  double amount = 0;
  // The blink of this slot, or one of the previous slot still closing.
  for (std::int64_t s = slot - 1; s <= slot; ++s) {
    const double start = static_cast<double>(s) * k.blink_interval +
                         k.blink_jitter * uniform(seed, {kBlinkKey, static_cast<std::uint64_t>(s)});
    if (start >= not_before) continue;
    amount = std::max(amount, lid_closure(k, (t - start) / k.blink_length));
  }
  return amount;
}

double blink(const animation::MotionTunables& k, const LifeMoment& m, bool in_pauses) {
  if (!in_pauses || !m.speaking()) return rest_blink(k, m.seed, m.server_seconds);
  // A blink of rest that began before the speech still finishes.
  double amount = rest_blink(k, m.seed, m.server_seconds, m.utterance_start());
  const UtteranceTimeline& t = *m.timeline;
  const double rate = t.sample_rate();
  const double length = k.blink_length * rate;
  const auto& phonemes = t.phonemes();
  const auto first = std::lower_bound(phonemes.begin(), phonemes.end(), m.position - length,
                                      [](const PhonemeSegment& p, double at) { return static_cast<double>(p.start) < at; });
  for (auto p = first; p != phonemes.end() && static_cast<double>(p->start) <= m.position; ++p) {
    if (!p->is_pause() || p->duration < static_cast<SampleIndex>(k.blink_pause * rate)) continue;
    const auto index = static_cast<std::uint64_t>(p - phonemes.begin());
    if (uniform(m.seed, {kBlinkKey, t.id(), index}) >= k.blink_pause_share) continue;
    amount = std::max(amount, lid_closure(k, (m.position - static_cast<double>(p->start)) / length));
  }
  return amount;
}

}  // namespace avspeech::life
