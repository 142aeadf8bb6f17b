#pragma once
// The engine benchmark's configuration, from its command line and passed on to the child
// processes it runs itself in.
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

}  // namespace avspeech::bench
