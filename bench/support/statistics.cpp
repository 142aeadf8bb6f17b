#include "bench/support/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "common/json_line.hpp"

namespace avspeech::bench {

Summary summarize(std::vector<double> values) {
  Summary s;
  s.n = values.size();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const auto rank = [&](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(values.size())));
    return values[std::clamp<std::size_t>(k, 1, values.size()) - 1];
  };
  s.min = values.front();
  s.max = values.back();
  s.p50 = rank(50);
  s.p99 = rank(99);
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  return s;
}

double median(std::vector<double> values) { return summarize(std::move(values)).p50; }

std::string summary_json(const Summary& s) {
  return JsonLine()
      .add("n", static_cast<std::uint64_t>(s.n))
      .add("min", s.min)
      .add("p50", s.p50)
      .add("p99", s.p99)
      .add("max", s.max)
      .add("mean", s.mean)
      .str();
}

}  // namespace avspeech::bench
