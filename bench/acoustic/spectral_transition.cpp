#include "bench/acoustic/spectral_transition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "bench/acoustic/band_levels.hpp"

namespace avspeech::acoustic {

std::optional<SpectralTransition> find_transition(const SpectralShape& shape, double from, double to, double min_db) {
  constexpr std::size_t D = SpectralShape::kCoefficients;
  const double hop = BandLevels::kHopSeconds;
  const auto first = static_cast<long long>(std::ceil(std::max(0.0, from) / hop));
  const auto last = std::min(static_cast<long long>(std::floor(to / hop)), static_cast<long long>(shape.frames()) - 1);
  const long long n = last - first + 1;
  // The part before may be empty (a transition can start where the window, a voiced
  // stretch, starts: at the voice's onset); the part after is at least 3 ms (it arrives).
  constexpr long long kMinAfter = 3;
  if (n < 8) return std::nullopt;
  // Prefix sums per coefficient of y_i and i * y_i, and of |y_i|^2, so that each candidate
  // ramp is fitted in O(D).
  std::vector<std::array<double, D>> s0(static_cast<std::size_t>(n + 1)), s1(static_cast<std::size_t>(n + 1));
  double total_square = 0;
  for (long long i = 0; i < n; ++i) {
    const auto& y = shape.at(static_cast<std::size_t>(first + i));
    for (std::size_t d = 0; d < D; ++d) {
      s0[static_cast<std::size_t>(i + 1)][d] = s0[static_cast<std::size_t>(i)][d] + y[d];
      s1[static_cast<std::size_t>(i + 1)][d] = s1[static_cast<std::size_t>(i)][d] + static_cast<double>(i) * y[d];
      total_square += y[d] * y[d];
    }
  }
  const auto sum = [&](const auto& s, long long a, long long b, std::size_t d) {  // over [a, b)
    return s[static_cast<std::size_t>(b)][d] - s[static_cast<std::size_t>(a)][d];
  };
  const long long max_ramp = static_cast<long long>(0.120 / hop);
  double best = std::numeric_limits<double>::infinity();
  std::optional<SpectralTransition> found;
  for (long long k1 = 0; k1 < n - kMinAfter; ++k1) {
    for (long long k2 = k1; k2 < std::min(n - kMinAfter, k1 + max_ramp); ++k2) {
      // y_i ~ a u_i + b (1 - u_i): u = 1 before k1, falls linearly to 0 at k2, 0 after.
      const double L = static_cast<double>(k2 - k1);
      double ramp_u = 0, ramp_uu = 0;  // sums over the ramp [k1, k2]
      if (k2 > k1) {
        ramp_u = (L + 1) / 2;
        ramp_uu = (L + 1) * (2 * L + 1) / (6 * L);
      }
      const double uu = static_cast<double>(k1) + ramp_uu;
      const double uv = ramp_u - ramp_uu;
      const double vv = static_cast<double>(n - 1 - k2) + (L + 1 - 2 * ramp_u + ramp_uu);
      const double det = uu * vv - uv * uv;
      if (det <= 1e-9) continue;
      double sse = total_square, change = 0;
      for (std::size_t d = 0; d < D; ++d) {
        double ramp_uy = 0;
        if (k2 > k1)
          ramp_uy = (static_cast<double>(k2) * sum(s0, k1, k2 + 1, d) - sum(s1, k1, k2 + 1, d)) / L;
        const double uy = sum(s0, 0, k1, d) + ramp_uy;
        const double vy = sum(s0, k1, n, d) - ramp_uy;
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
