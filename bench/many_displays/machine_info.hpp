#pragma once
// The machine and the moment a run was made, for the report.
#include <string>

namespace avspeech::many_displays {

struct MachineInfo {
  long nproc = 0;
  std::string cpu_model, kernel, date, load_average;
};

MachineInfo describe_machine();
std::string load_average();  // "1 5 15" minutes, from /proc/loadavg

}  // namespace avspeech::many_displays
