#include "bench/engine/bench_util.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <numeric>
#include <stdexcept>

#include <fcntl.h>
#include <sched.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "common/json_line.hpp"

extern char** environ;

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

std::vector<int> allowed_cpus() {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

bool pin_to_cpu(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return sched_setaffinity(0, sizeof set, &set) == 0;
}

std::int64_t wall_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

std::int64_t process_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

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

Child spawn_piped(const std::vector<std::string>& argv) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);  // dup2 clears O_CLOEXEC on fd 1
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int error = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (error != 0) {
    close(fds[0]);
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(error));
  }
  return Child{pid, fds[0]};
}

int finish_child(Child& child, std::string& output) {
  char buffer[65536];
  for (;;) {
    const ssize_t n = read(child.out_fd, buffer, sizeof buffer);
    if (n > 0) {
      output.append(buffer, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;
  }
  close(child.out_fd);
  child.out_fd = -1;
  int status = 0;
  while (waitpid(child.pid, &status, 0) < 0 && errno == EINTR) {
  }
  child.pid = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string self_path() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe");
  return exe.string();
}

}  // namespace avspeech::bench
