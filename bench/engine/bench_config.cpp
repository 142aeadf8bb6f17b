#include "bench/engine/bench_config.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace avspeech::bench {

std::vector<std::string> Config::child_args() const {
  return {"--rtf-calls",       std::to_string(rtf_calls),       "--requests",       std::to_string(requests),
          "--warmup-requests", std::to_string(warmup_requests), "--long-words",     std::to_string(long_words),
          "--sink-latency-ms", std::to_string(sink_latency_ms), "--sink-period-ms", std::to_string(sink_period_ms),
          "--buffer-ms",       std::to_string(buffer_ms)};
}

std::string parse_args(const std::vector<std::string>& args, Config& config, std::string& mode) {
  const std::vector<std::pair<std::string, int*>> numbers = {
      {"--rtf-processes", &config.rtf_processes}, {"--rtf-calls", &config.rtf_calls},
      {"--requests", &config.requests},           {"--warmup-requests", &config.warmup_requests},
      {"--long-words", &config.long_words},       {"--cli-runs", &config.cli_runs},
      {"--sink-latency-ms", &config.sink_latency_ms}, {"--sink-period-ms", &config.sink_period_ms},
      {"--buffer-ms", &config.buffer_ms},         {"--cpu", &config.cpu}};
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& name = args[i];
    if (name == "--help" || name == "-h") return "help";
    if (i + 1 >= args.size()) return "missing value after " + name;
    const std::string& value = args[++i];
    if (name == "--json") {
      config.json_path = value;
      continue;
    }
    if (name == "--mode") {
      mode = value;
      continue;
    }
    const auto it = std::find_if(numbers.begin(), numbers.end(), [&](const auto& n) { return n.first == name; });
    if (it == numbers.end()) return "unknown option " + name;
    try {
      std::size_t used = 0;
      *it->second = std::stoi(value, &used);
      const int lowest = it->second == &config.cpu ? -1 : 0;
      if (used != value.size() || *it->second < lowest) throw std::invalid_argument(value);
    } catch (const std::exception&) {
      return "invalid value for " + name + ": " + value;
    }
  }
  if (config.rtf_calls < 1 || config.requests < 1 || config.rtf_processes < 1 || config.sink_period_ms < 1)
    return "--rtf-calls, --rtf-processes, --requests and --sink-period-ms must be at least 1";
  return {};
}

}  // namespace avspeech::bench
