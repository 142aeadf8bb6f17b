#pragma once
// What /proc says of a process the test started (a server, a kiosk): its memory, its open
// descriptors, the CPU it used. For tests that check a hostile client cannot grow or spin it.
#include <cstddef>
#include <cstdint>
#include <string>

#include <sys/types.h>

namespace avspeech::test {

// A "NAME:   123 kB" field of /proc/PID/status, in KiB; -1 when it is not there.
std::int64_t status_kib(pid_t pid, const std::string& field);
inline std::int64_t resident_kib(pid_t pid) { return status_kib(pid, "VmRSS"); }
std::size_t open_descriptors(pid_t pid);
// User and system CPU time so far.
double cpu_seconds(pid_t pid);

}  // namespace avspeech::test
