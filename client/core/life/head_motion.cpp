#include "client/core/life/head_motion.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "client/core/expression_layer.hpp"
#include "client/core/life/seeded.hpp"
#include "client/core/life/voice_pitch.hpp"

namespace avspeech::life {
namespace {

using animation::MotionTunables;

// The voice's mean weighs most this far back (voice_pitch.hpp): a few syllables, so that the
// head follows each phrase's rises and falls about the voice's own level.
constexpr double kMeanSeconds = 1.5;
// The head follows the pitch fully once the mean has this much weight, about a second of
// voice (the mean of a voice just begun is not yet its level): weight / (weight + this).
constexpr double kMeanWeightHalf = 10;
// After a breath the head lowers again over this long, as the speech goes on.
constexpr double kBreathOutSeconds = 1.5;
// How long speech takes over from the breathing of rest at an utterance's start.
constexpr double kRestHandOverSeconds = 0.5;

// Where a sentence ends: where the next one starts, or where the utterance does once that is known.
std::optional<SampleIndex> sentence_end(const UtteranceTimeline& t, std::size_t i) {
  if (i + 1 < t.sentences().size()) return t.sentences()[i + 1].start;
  if (t.finished()) return t.covered_end();
  return std::nullopt;
}

// Where phrases start: each sentence, and the sound after each breath (a pause long enough).
std::vector<SampleIndex> phrase_starts(const UtteranceTimeline& t, SampleIndex breath_pause) {
  std::vector<SampleIndex> starts;
  for (const auto& s : t.sentences()) starts.push_back(s.start);
  for (const auto& p : t.phonemes())
    if (p.is_pause() && p.duration >= breath_pause) starts.push_back(p.end());
  std::sort(starts.begin(), starts.end());
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
  return starts;
}

}  // namespace

double pitch_following_voice(const MotionTunables& k, const UtteranceTimeline& t, double position) {
  const double rate = t.sample_rate();
  const SmoothedPitch now = smoothed_pitch(t, position, k.prosody_smoothing * rate);
  const std::optional<VoiceMean> mean = mean_pitch_before(t, position, kMeanSeconds * rate);
  if (!mean || now.voicing <= 0) return 0;
  const double settled = mean->weight / (mean->weight + kMeanWeightHalf);
  return k.head_f0_pitch * (now.semitones - mean->semitones) * now.voicing * settled;
}

double nods(const MotionTunables& k, const UtteranceTimeline& t, double position) {
  const double rate = t.sample_rate();
  const double length = k.nod_length * rate, gap = k.nod_min_gap * rate;
  const auto& phonemes = t.phonemes();
  // A vowel's accent: its pitch peak, where it rises far enough above the voice's mean.
  const auto accent = [&](std::size_t i) -> std::optional<SampleIndex> {
    if (!is_vowel(t, i)) return std::nullopt;
    const std::optional<PitchPeak> peak = vowel_peak(t, phonemes[i]);
    if (!peak) return std::nullopt;
    const std::optional<VoiceMean> mean = mean_pitch_before(t, static_cast<double>(phonemes[i].start), kMeanSeconds * rate);
    if (!mean || peak->semitones - mean->semitones < k.nod_min_rise) return std::nullopt;
    return peak->position;
  };
  // The vowels whose nod is under way. An accent within a gap after another one nods not:
  // a rule of the two vowels alone, so that a nod never appears or vanishes midway.
  const auto first = std::lower_bound(phonemes.begin(), phonemes.end(), position - length,
                                      [](const PhonemeSegment& p, double at) { return static_cast<double>(p.end()) < at; });
  double beat = 0;
  for (auto p = first; p != phonemes.end() && static_cast<double>(p->start) <= position + length / 4; ++p) {
    const auto index = static_cast<std::size_t>(p - phonemes.begin());
    const std::optional<SampleIndex> at = accent(index);
    if (!at) continue;
    bool too_soon = false;
    for (std::size_t j = index; j-- > 0 && !too_soon && static_cast<double>(*at - phonemes[j].end()) < gap;)
      if (const auto before = accent(j)) too_soon = static_cast<double>(*at - *before) < gap;
    if (too_soon) continue;
    // Up with the accent's pitch, then down past rest a quarter of a nod later, and back.
    const double u = (position - static_cast<double>(*at)) / length + 0.25;
    if (u > 0 && u < 1 && std::abs(std::sin(6.283185307179586 * u)) > std::abs(beat)) beat = std::sin(6.283185307179586 * u);
  }
  return k.nod * beat;
}

double settle(const MotionTunables& k, const UtteranceTimeline& t, double position) {
  const double span = k.settle_length * t.sample_rate();
  double amount = 0;
  for (std::size_t i = 0; i < t.sentences().size(); ++i) {
    if (t.sentences()[i].question) continue;
    const std::optional<SampleIndex> end = sentence_end(t, i);
    if (!end) continue;
    const double e = static_cast<double>(*end);
    if (position < e - span || position > e + span) continue;
    amount = std::max(amount, position < e ? smoothstep((position - (e - span)) / span) : 1 - smoothstep((position - e) / span));
  }
  return -k.settle * amount;
}

double phrase_yaw(const MotionTunables& k, const LifeMoment& m) {
  const UtteranceTimeline& t = *m.timeline;
  const double turn = k.settle_length * t.sample_rate();
  const std::vector<SampleIndex> starts = phrase_starts(t, static_cast<SampleIndex>(k.breath_pause * t.sample_rate()));
  // Each phrase turns the head from where it was when the phrase began (the viewer, before the
  // first) to the phrase's own yaw, so a phrase that starts before the last turn is done
  // carries on from there.
  double yaw = 0;
  for (std::size_t j = 0; j < starts.size() && static_cast<double>(starts[j]) <= m.position; ++j) {
    const double to = k.phrase_yaw * signed_uniform(m.seed, {kYawKey, t.id(), j});
    const double until = j + 1 < starts.size() ? std::min(m.position, static_cast<double>(starts[j + 1])) : m.position;
    yaw += (to - yaw) * smoothstep((until - static_cast<double>(starts[j])) / turn);
  }
  return yaw;
}

Gesture gestures(const MotionTunables& k, const UtteranceTimeline& t, double position) {
  constexpr double kTwoPi = 6.283185307179586;
  const double length = k.gesture_length * t.sample_rate();
  Gesture g;
  for (const auto& mark : t.marks()) {
    const double u = (position - static_cast<double>(mark.position)) / length;
    if (u <= 0 || u >= 1) continue;
    if (mark.name == "nod") g.pitch_deg -= k.gesture_nod * hump(u);
    if (mark.name == "shake") g.yaw_deg += k.gesture_shake * std::sin(2 * kTwoPi * u) * std::sin(kTwoPi / 2 * u);
  }
  return g;
}

double breath(const MotionTunables& k, const LifeMoment& m) {
  if (!m.speaking()) return 0.5 * (1 - std::cos(6.283185307179586 * m.server_seconds / k.breath_period));
  const UtteranceTimeline& t = *m.timeline;
  const double rate = t.sample_rate();
  const double lead = k.breath_lead * rate, out = kBreathOutSeconds * rate;
  // The breath of rest, handed over to speech's over its first moments.
  const double rest_cycle = 0.5 * (1 - std::cos(6.283185307179586 * m.utterance_start() / k.breath_period));
  double lifted = rest_cycle * (1 - smoothstep(m.seconds_in() / kRestHandOverSeconds));
  for (const auto& p : t.phonemes()) {
    if (!p.is_pause() || p.duration < static_cast<SampleIndex>(k.breath_pause * rate)) continue;
    const double sound = static_cast<double>(p.end());
    if (m.position < sound - lead || m.position > sound + out) continue;
    lifted = std::max(lifted, m.position < sound ? smoothstep((m.position - (sound - lead)) / lead)
                                                 : 1 - smoothstep((m.position - sound) / out));
  }
  return lifted;
}

HeadPose head_motion(const MotionTunables& k, const LifeMoment& m) {
  HeadPose h;
  h.yaw_deg = k.idle_drift * drift(m.seed, kYawKey, m.server_seconds, k.idle_drift_period);
  h.pitch_deg = k.idle_drift * drift(m.seed, kPitchKey, m.server_seconds, k.idle_drift_period);
  h.roll_deg = 0.5 * k.idle_drift * drift(m.seed, kRollKey, m.server_seconds, k.idle_drift_period);
  const double lifted = breath(k, m);
  h.rise = k.breath_rise * lifted * animation::kHeadRiseRange;
  if (!m.speaking()) return h;
  const UtteranceTimeline& t = *m.timeline;
  const auto sample = static_cast<SampleIndex>(std::llround(m.position));
  const double question = ExpressionLayer::question_envelope(k.question_brow_ramp, &t, sample);
  h.pitch_deg += pitch_following_voice(k, t, m.position) + nods(k, t, m.position) + settle(k, t, m.position) +
                 k.question_raise * question;
  h.roll_deg += k.question_tilt * question;
  const Gesture asked = gestures(k, t, m.position);
  h.pitch_deg += asked.pitch_deg;
  h.yaw_deg += phrase_yaw(k, m) + asked.yaw_deg;
  return h;
}

}  // namespace avspeech::life
