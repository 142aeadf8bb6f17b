#include "bench/acoustic/spectral_transition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "bench/acoustic/band_levels.hpp"

namespace avspeech::acoustic {

std::optional<SpectralTransition> find_transition(const SpectralShape& shape, double from, double to, double min_db) {
  constexpr std::size_t D = SpectralShape::kCoefficients;
  constexpr auto S = static_cast<long long>(SpectralShape::kSmoothing);
  const double hop = BandLevels::kHopSeconds;
  const auto first = static_cast<long long>(std::ceil(std::max(0.0, from) / hop));
  const auto last = std::min(static_cast<long long>(std::floor(to / hop)), static_cast<long long>(shape.frames()) - 1);
  const long long n = last - first + 1;
  // The part before may be empty (a transition can start where the window, a voiced
  // stretch, starts: at the voice's onset); the part after is at least 3 ms (it arrives).
  constexpr long long kMinAfter = 3;
  if (n < 8) return std::nullopt;
  std::vector<std::array<double, D>> y(static_cast<std::size_t>(n));
  std::array<double, D> y_sum{};
  double total_square = 0;
  for (long long i = 0; i < n; ++i) {
    y[static_cast<std::size_t>(i)] = shape.at(static_cast<std::size_t>(first + i));
    for (std::size_t d = 0; d < D; ++d) {
      y_sum[d] += y[static_cast<std::size_t>(i)][d];
      total_square += y[static_cast<std::size_t>(i)][d] * y[static_cast<std::size_t>(i)][d];
    }
  }
  // The model is flat - ramp - flat before the shape's smoothing: u(j) = 1 before the ramp,
  // falling linearly to 0 across it, 0 after, over frames j = -S .. n-1+S; the frames seen
  // are its mean over +-S, fitted as a u_s + b (1 - u_s). So the ramp found is the sound's,
  // not the smoothing's.
  const long long max_ramp = static_cast<long long>(0.120 / hop);
  std::vector<double> cumulative(static_cast<std::size_t>(n + 2 * S + 1)), smoothed(static_cast<std::size_t>(n));
  double best = std::numeric_limits<double>::infinity();
  std::optional<SpectralTransition> found;
  for (long long k1 = 0; k1 < n - kMinAfter; ++k1) {
    for (long long k2 = k1; k2 < std::min(n - kMinAfter, k1 + max_ramp); ++k2) {
      for (long long j = -S; j < n + S; ++j) {
        const double u = j < k1 ? 1.0 : j >= k2 ? 0.0 : static_cast<double>(k2 - j) / static_cast<double>(k2 - k1);
        cumulative[static_cast<std::size_t>(j + S + 1)] = cumulative[static_cast<std::size_t>(j + S)] + u;
      }
      double uu = 0, vv = 0, uv = 0;
      for (long long i = 0; i < n; ++i) {
        const double us = (cumulative[static_cast<std::size_t>(i + 2 * S + 1)] - cumulative[static_cast<std::size_t>(i)]) /
                          static_cast<double>(2 * S + 1);
        smoothed[static_cast<std::size_t>(i)] = us;
        uu += us * us;
        vv += (1 - us) * (1 - us);
        uv += us * (1 - us);
      }
      const double det = uu * vv - uv * uv;
      if (det <= 1e-9) continue;
      double sse = total_square, change = 0;
      for (std::size_t d = 0; d < D; ++d) {
        double uy = 0;
        for (long long i = 0; i < n; ++i) uy += smoothed[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(i)][d];
        const double vy = y_sum[d] - uy;
        const double a = (uy * vv - vy * uv) / det, b = (vy * uu - uy * uv) / det;
        sse += -2 * (a * uy + b * vy) + a * a * uu + 2 * a * b * uv + b * b * vv;
        change += (b - a) * (b - a);
      }
      const double change_db = std::sqrt(change / SpectralShape::kBands);
      if (change_db < min_db) continue;
      if (sse < best) {
        best = sse;
        found = SpectralTransition{static_cast<double>(first + k1) * hop, static_cast<double>(first + k2) * hop, change_db};
      }
    }
  }
  return found;
}

}  // namespace avspeech::acoustic
