#include "client/core/life/voice_pitch.hpp"

#include <algorithm>
#include <cmath>

namespace avspeech::life {
namespace {

// The frames at positions in [from, to).
std::pair<std::vector<ProsodyFrame>::const_iterator, std::vector<ProsodyFrame>::const_iterator> frames_in(
    const UtteranceTimeline& t, double from, double to) {
  const auto& frames = t.prosody();
  const auto by_position = [](const ProsodyFrame& f, double p) { return static_cast<double>(f.position) < p; };
  const auto first = std::lower_bound(frames.begin(), frames.end(), from, by_position);
  const auto last = std::lower_bound(first, frames.end(), to, by_position);
  return {first, last};
}

bool vowel_viseme(Viseme v) {
  return v == Viseme::aa || v == Viseme::E || v == Viseme::ih || v == Viseme::oh || v == Viseme::ou;
}

}  // namespace

double semitones(double hz) { return 12 * std::log2(hz / 100.0); }

std::optional<VoiceMean> mean_pitch_before(const UtteranceTimeline& t, double position, double tau) {
  constexpr double kReach = 8;  // taus back: the kernel's weight beyond is 0.3 % of its whole
  const auto [first, last] = frames_in(t, position - kReach * tau, position);
  double sum = 0, weight = 0;
  for (auto f = first; f != last; ++f)
    if (f->f0_hz > 0) {
      const double u = (position - static_cast<double>(f->position)) / tau;
      const double w = u * std::exp(-u);
      sum += w * semitones(f->f0_hz);
      weight += w;
    }
  if (weight <= 0) return std::nullopt;
  return VoiceMean{sum / weight, weight};
}

SmoothedPitch smoothed_pitch(const UtteranceTimeline& t, double position, double sigma) {
  const auto [first, last] = frames_in(t, position - 3 * sigma, position + 3 * sigma);
  double all = 0, voiced = 0, sum = 0;
  for (auto f = first; f != last; ++f) {
    const double d = (static_cast<double>(f->position) - position) / sigma;
    const double w = std::exp(-0.5 * d * d);
    all += w;
    if (f->f0_hz > 0) {
      voiced += w;
      sum += w * semitones(f->f0_hz);
    }
  }
  if (voiced <= 0) return {};
  return {sum / voiced, voiced / all};
}

std::optional<PitchPeak> vowel_peak(const UtteranceTimeline& t, const PhonemeSegment& vowel) {
  const auto [first, last] =
      frames_in(t, static_cast<double>(vowel.start), static_cast<double>(vowel.end()));
  std::optional<PitchPeak> peak;
  for (auto f = first; f != last; ++f)
    if (f->f0_hz > 0 && (!peak || semitones(f->f0_hz) > peak->semitones)) peak = PitchPeak{f->position, semitones(f->f0_hz)};
  return peak;
}

bool is_vowel(const UtteranceTimeline& t, std::size_t phoneme_index) {
  const auto& visemes = t.visemes();
  const auto it = std::lower_bound(visemes.begin(), visemes.end(), phoneme_index,
                                   [](const VisemeSegment& v, std::size_t i) { return v.phoneme < i; });
  return it != visemes.end() && it->phoneme == phoneme_index && vowel_viseme(it->viseme);
}

}  // namespace avspeech::life
