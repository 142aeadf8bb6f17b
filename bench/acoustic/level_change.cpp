#include "bench/acoustic/level_change.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace avspeech::acoustic {
namespace {

double level_at(const BandLevels& levels, Band band, long long k, Level level) {
  const auto frame = static_cast<std::size_t>(std::clamp<long long>(k, 0, static_cast<long long>(levels.frames()) - 1));
  return level == Level::per_period ? levels.synchronous(band, frame) : levels.level(band, frame);
}

// The analysis window spreads a change over half its length on each side, but in dB the
// spread shows unevenly (a step from silence shows almost at once, a fade-in hardly at
// all): half of it is taken off, which puts the steps and fades of the detector's test
// (tests/test_acoustic_detector.cpp) within 3 ms. A level averaged over a glottal period
// (band_levels.hpp) is spread by half the period on each side as well; half of that is taken
// off too, by the period where the ramp's end lies (none where the sound there is not
// periodic: a fall into silence ends on the window's spread alone).
double smear(const BandLevels& levels, double seconds, Level level) {
  const auto k = static_cast<std::size_t>(std::llround(seconds / BandLevels::kHopSeconds));
  return BandLevels::kWindowSeconds / 4 + (level == Level::per_period ? levels.glottal_period(k) / 4 : 0);
}

}  // namespace

std::optional<LevelChange> find_change(const BandLevels& levels, Band band, Change direction, double from, double to,
                                       double min_db, Level level) {
  const double hop = BandLevels::kHopSeconds;
  const auto first = static_cast<long long>(std::ceil(std::max(0.0, from) / hop));
  const auto last = std::min(static_cast<long long>(std::floor(to / hop)), static_cast<long long>(levels.frames()) - 1);
  if (last - first < 4) return std::nullopt;
  std::vector<double> y;
  for (long long k = first; k <= last; ++k) y.push_back(level_at(levels, band, k, level));
  const auto n = static_cast<long long>(y.size());
  // Prefix sums of y and y^2 for the flat parts.
  std::vector<double> s(y.size() + 1, 0), s2(y.size() + 1, 0);
  for (std::size_t i = 0; i < y.size(); ++i) {
    s[i + 1] = s[i] + y[i];
    s2[i + 1] = s2[i] + y[i] * y[i];
  }
  double best = std::numeric_limits<double>::infinity();
  LevelChange found;
  bool any = false;
  const long long max_ramp = static_cast<long long>(0.080 / hop);
  for (long long k1 = 1; k1 < n - 1; ++k1) {
    for (long long k2 = k1; k2 < std::min(n - 1, k1 + max_ramp); ++k2) {
      // y ~ c1 u + c2 v with u = 1 before k1, falling linearly to 0 at k2, 0 after; v = 1 - u.
      double uu = 0, vv = 0, uv = 0, uy = 0, vy = 0;
      uu = static_cast<double>(k1);
      uy = s[static_cast<std::size_t>(k1)];
      vv = static_cast<double>(n - 1 - k2);
      vy = s[static_cast<std::size_t>(n)] - s[static_cast<std::size_t>(k2 + 1)];
      for (long long i = k1; i <= k2; ++i) {
        const double u = k2 > k1 ? static_cast<double>(k2 - i) / static_cast<double>(k2 - k1) : 0.0;
        const double v = 1 - u;
        uu += u * u;
        vv += v * v;
        uv += u * v;
        uy += u * y[static_cast<std::size_t>(i)];
        vy += v * y[static_cast<std::size_t>(i)];
      }
      const double det = uu * vv - uv * uv;
      if (det <= 1e-12) continue;
      const double c1 = (uy * vv - vy * uv) / det, c2 = (vy * uu - uy * uv) / det;
      const double change = direction == Change::rise ? c2 - c1 : c1 - c2;
      if (change < min_db) continue;
      const double sse = s2[static_cast<std::size_t>(n)] - 2 * (c1 * uy + c2 * vy) + c1 * c1 * uu + 2 * c1 * c2 * uv +
                         c2 * c2 * vv;
      // Among fits of equal quality the larger change wins (a window holding two changes).
      const double score = sse - 1e-3 * change;
      if (score < best) {
        best = score;
        any = true;
        found.before_db = c1;
        found.after_db = c2;
        found.ramp_start = static_cast<double>(first + k1) * hop;
        found.ramp_end = static_cast<double>(first + k2) * hop;
      }
    }
  }
  if (!any) return std::nullopt;
  found.ramp_start += smear(levels, found.ramp_start, level);
  found.ramp_end -= smear(levels, found.ramp_end, level);
  found.landmark = direction == Change::rise ? found.ramp_start : found.ramp_end;
  return found;
}

double end_of_first_fall(const BandLevels& levels, Band band, double from, const LevelChange& fall, double min_db,
                         Level level) {
  const double hop = BandLevels::kHopSeconds;
  const auto first = static_cast<long long>(std::ceil(std::max(0.0, from) / hop));
  // The ramp's end as fitted, before its smear was taken off.
  const auto last = static_cast<long long>(std::llround((fall.ramp_end + smear(levels, fall.ramp_end, level)) / hop));
  double highest = -1e9, lowest = 1e9;
  long long lowest_at = -1;
  // The fall is from the voiced sound before it: the level counts from the window's first
  // periodic frame on (a consonant before that sound, its level swinging with each pulse in
  // a 10 ms window, is not where the fall starts).
  long long start = first;
  if (level == Level::per_period)
    while (start <= last && levels.glottal_period(static_cast<std::size_t>(start)) <= 0) ++start;
  for (long long k = start; k <= last; ++k) {
    const double y = level_at(levels, band, k, level);
    if (lowest_at < 0) {
      highest = std::max(highest, y);
      if (y > highest - min_db) continue;
    }
    if (y < lowest) {
      lowest = y;
      lowest_at = k;
    }
    if (y >= lowest + kOpeningDb) {
      const double end = static_cast<double>(lowest_at) * hop;
      return end - smear(levels, end, level);
    }
  }
  return fall.landmark;
}

}  // namespace avspeech::acoustic
