#pragma once
// The machine and the moment a run was made, for the benchmarks' reports.
#include <string>

namespace avspeech::bench {

struct Machine {
  long nproc = 0;
  std::string cpu_model;     // "unknown" where /proc/cpuinfo names none
  std::string kernel;        // "Linux 6.1.0-18-amd64 x86_64"
  std::string date;          // local time, "2024-05-01T12:00:00+0200"
  std::string load_average;  // when described
};

Machine describe_machine();
// "1 5 15" minutes, from /proc/loadavg: other work on the machine shows in wall-clock figures.
std::string load_average();

}  // namespace avspeech::bench
