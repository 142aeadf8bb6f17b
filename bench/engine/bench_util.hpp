#pragma once
// Shared pieces of the benchmark: its configuration (passed on to the child processes),
// clocks, statistics, and running a program with its standard output on a pipe.
#include <cstdint>
#include <string>
#include <vector>

namespace avspeech::bench {

struct Config {
  int rtf_processes = 25;    // processes per side (raw library, SpeechEngine), interleaved
  int rtf_calls = 3;         // timed paragraph calls per process, after one untimed warm-up call
  int requests = 200;        // latency requests per text
  int warmup_requests = 3;   // latency requests per text before those, reported apart
  int long_words = 5000;     // length of the long text
  int cli_runs = 30;         // espeak-ng command runs
  int sink_latency_ms = 10;  // VirtualSink output latency
  int sink_period_ms = 5;    // VirtualSink wake-up period (its "buffer")
  int buffer_ms = 50;        // eSpeak NG chunk length, as SpeechEngine::Options' default
  int cpu = -1;              // the CPU the speed measurements run on; -1 = the highest allowed one
  std::string json_path;

  // The options a child process needs, as command-line arguments (without --cpu).
  std::vector<std::string> child_args() const;
};

// Parses `--name value` pairs into `config`; returns an error message, empty when fine.
std::string parse_args(const std::vector<std::string>& args, Config& config, std::string& mode);

// The CPUs this process may run on, and pinning this process (and the threads it starts
// later) to one of them.
std::vector<int> allowed_cpus();
bool pin_to_cpu(int cpu);

// Nanoseconds of the steady clock (the server's clock) and of this process's CPU time.
std::int64_t wall_ns();
std::int64_t process_cpu_ns();

struct Summary {
  std::size_t n = 0;
  double min = 0, p50 = 0, p99 = 0, max = 0, mean = 0;
};
// Percentiles by the nearest-rank method (p99 of 200 values is the 198th smallest).
Summary summarize(std::vector<double> values);
std::string summary_json(const Summary& s);
double median(std::vector<double> values);

// A child process whose standard output is a pipe; its standard error is ours.
struct Child {
  int pid = -1;
  int out_fd = -1;
};
// Starts `argv` (argv[0] is searched on PATH when it has no slash). Throws on failure.
Child spawn_piped(const std::vector<std::string>& argv);
// Reads the pipe to its end, then waits for the child; returns its exit status (-1 on a signal).
int finish_child(Child& child, std::string& output);

// This program's own path, for re-running itself in another mode.
std::string self_path();

}  // namespace avspeech::bench
