#pragma once
// Summaries of a benchmark's measurements: nearest-rank percentiles, and their JSON form.
#include <cstddef>
#include <string>
#include <vector>

namespace avspeech::bench {

struct Summary {
  std::size_t n = 0;
  double min = 0, p50 = 0, p99 = 0, max = 0, mean = 0;
};
// Percentiles by the nearest-rank method (p99 of 200 values is the 198th smallest).
Summary summarize(std::vector<double> values);
double median(std::vector<double> values);
// {"n":..,"min":..,"p50":..,"p99":..,"max":..,"mean":..}
std::string summary_json(const Summary& s);

}  // namespace avspeech::bench
