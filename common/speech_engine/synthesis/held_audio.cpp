#include "common/speech_engine/synthesis/held_audio.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <unordered_map>

namespace avspeech {
namespace {

// The level (dB of the mean square) of the held samples within window/2 of t, after a
// first-order pre-emphasis (x[i] - 0.95 x[i-1]): a nasal's murmur and a voice bar sound
// mostly below 400 Hz, the vowel after them in its formants, so the opening shows as soon
// as the formants grow rather than once the whole level has. `energy`: the running sum of
// 400 times those squares from sample `first` (energy[0] = 0) up to `last`.
double level_db(const std::vector<std::int64_t>& energy, SampleIndex t, SampleIndex window, SampleIndex first,
                       SampleIndex last) {
  const SampleIndex lo = std::max(first, t - window / 2), hi = std::min(last, t + window / 2);
  if (hi <= lo) return 0;
  const double sum =
      static_cast<double>(energy[static_cast<std::size_t>(hi - first)] - energy[static_cast<std::size_t>(lo - first)]) /
      400.0;  // (20 x)^2 = 400 x^2
  return 10 * std::log10(sum / static_cast<double>(hi - lo) + 1.0);
}

}  // namespace

void HeldAudio::append(std::span<const std::int16_t> samples) {
  held_.insert(held_.end(), samples.begin(), samples.end());
  produced_ += static_cast<SampleIndex>(samples.size());
}

std::span<const std::int16_t> HeldAudio::before(SampleIndex end) const {
  const auto count = static_cast<std::size_t>(std::clamp<SampleIndex>(end - released_, 0, produced_ - released_));
  return {held_.data(), count};
}

void HeldAudio::release(SampleIndex end) {
  const std::size_t count = before(end).size();
  held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(count));
  released_ = std::max(released_, std::min(end, produced_));
}

SampleIndex HeldAudio::trailing_silence_start(SampleIndex from, SampleIndex to) const {
  constexpr int kSilent = 64;  // about -54 dBFS: eSpeak NG's silences are digital zeros
  from = std::max(from, released_);
  to = std::min(to, produced_);
  SampleIndex start = to;
  while (start > from && std::abs(held_[static_cast<std::size_t>(start - 1 - released_)]) <= kSilent) --start;
  return start;
}

SampleIndex HeldAudio::rise_start(SampleIndex from, SampleIndex to, SampleIndex window, double margin_db) const {
  from = std::max(from, released_);
  to = std::min(to, produced_);
  if (to - from < 2) return std::max(to, from);
  const SampleIndex step = std::max<SampleIndex>(1, window / 10);
  const std::vector<double> level = levels(from, to, window, step);
  const double lowest = *std::min_element(level.begin(), level.end());
  if (level.back() - lowest <= 2 * margin_db) return to;
  for (std::size_t i = level.size(); i-- > 0;)
    if (level[i] <= lowest + margin_db) return std::min(to, from + static_cast<SampleIndex>(i) * step);
  return from;
}

SampleIndex HeldAudio::loudest(SampleIndex from, SampleIndex to, SampleIndex window) const {
  from = std::max(from, released_);
  to = std::min(to, produced_);
  if (to - from < 2) return from;
  const SampleIndex step = std::max<SampleIndex>(1, window / 10);
  const std::vector<double> level = levels(from, to, window, step);
  const auto top = std::max_element(level.begin(), level.end());
  return std::min(to, from + static_cast<SampleIndex>(top - level.begin()) * step);
}

SampleIndex HeldAudio::approach_start(SampleIndex from, SampleIndex to, SampleIndex target, double margin_db) const {
  const SampleIndex requested = to;
  const auto window = static_cast<SampleIndex>(envelope_.window());
  // Window starts whose window lies in the held audio; a point's window is centred on it.
  const SampleIndex lowest = released_, highest = produced_ - window;
  if (highest < lowest) return requested;
  const SampleIndex step = std::max<SampleIndex>(1, window / 10);
  const SampleIndex first = std::max(from - window / 2, lowest), last = std::min(to - window / 2, highest);
  if (last - first < 2 * step) return requested;
  // Shapes averaged over +-kSmoothing steps (about one pitch period of a low voice): a
  // window shorter than a period sees part of one, and its shape flickers with the pulses.
  constexpr SampleIndex kSmoothing = 4;
  // Each window's shape once: neighbouring points share all but one of their windows (the
  // DFTs are the aligner's largest cost, several times the synthesis in a sanitizer build).
  std::unordered_map<SampleIndex, SpectralEnvelope::Shape> shapes;
  const auto shape_at = [&](SampleIndex s) -> const SpectralEnvelope::Shape& {
    auto [it, added] = shapes.try_emplace(s);
    if (added) it->second = envelope_.at(held_, static_cast<std::size_t>(s - released_));
    return it->second;
  };
  const auto smoothed = [&](SampleIndex start) {
    SpectralEnvelope::Shape sum;
    int count = 0;
    for (SampleIndex j = -kSmoothing; j <= kSmoothing; ++j) {
      const SampleIndex s = start + j * step;
      if (s < lowest || s > highest) continue;
      const SpectralEnvelope::Shape& shape = shape_at(s);
      if (sum.empty()) sum.assign(shape.size(), 0.0);
      for (std::size_t b = 0; b < shape.size(); ++b) sum[b] += shape[b];
      ++count;
    }
    for (double& v : sum) v /= count;
    return sum;
  };
  const SpectralEnvelope::Shape goal = smoothed(std::clamp(target - window / 2, lowest, highest));
  std::vector<double> distance;
  for (SampleIndex s = first; s <= last; s += step) distance.push_back(SpectralEnvelope::distance_db(smoothed(s), goal));
  const double farthest = *std::max_element(distance.begin(), distance.end());
  if (farthest - distance.back() <= 2 * margin_db) return requested;
  for (std::size_t i = distance.size(); i-- > 0;)
    if (distance[i] >= farthest - margin_db) return std::min(requested, first + window / 2 + static_cast<SampleIndex>(i) * step);
  return requested;
}

// The level (level_db) at from, from + step, ..., to, of held samples (from >= released_,
// to <= produced_).
std::vector<double> HeldAudio::levels(SampleIndex from, SampleIndex to, SampleIndex window, SampleIndex step) const {
  // The windows overlap tenfold: one running sum of the pre-emphasized squares over the
  // whole span gives each window's energy at once (summed window by window, this was the
  // engine's largest cost of its own: 1.1 % of its CPU in a profile, eSpeak NG 90 %).
  const SampleIndex first = std::max(released_ + 1, from - window / 2);
  const SampleIndex last = std::min(produced_, to + window / 2);
  // In integers (20 x[i] - 19 x[i-1] is 20 times the pre-emphasized sample, exactly): an
  // integer running sum has no floating-point add's latency to wait for at every sample.
  std::vector<std::int64_t> energy(1, 0);
  energy.reserve(static_cast<std::size_t>(std::max<SampleIndex>(0, last - first)) + 1);
  for (SampleIndex i = first; i < last; ++i) {
    const std::int64_t x = 20 * std::int64_t{held_[static_cast<std::size_t>(i - released_)]} -
                           19 * std::int64_t{held_[static_cast<std::size_t>(i - 1 - released_)]};
    energy.push_back(energy.back() + x * x);
  }
  std::vector<double> level;
  for (SampleIndex t = from; t <= to; t += step) level.push_back(level_db(energy, t, window, first, last));
  return level;
}

}  // namespace avspeech
