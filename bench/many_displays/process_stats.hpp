#pragma once
// What /proc says about a process: CPU time used and memory, and this process's limit on
// open files (1,000 sockets need more than the usual 1,024).
#include <chrono>
#include <cstdint>
#include <optional>

#include <sys/types.h>

namespace avspeech::many_displays {

// utime + stime from /proc/PID/stat; nullopt once the process is gone.
std::optional<std::chrono::nanoseconds> cpu_time(pid_t pid);

struct MemoryUse {
  std::int64_t peak_kb = 0;  // VmHWM: the resident set's high-water mark
  std::int64_t rss_kb = 0;   // VmRSS now
};
std::optional<MemoryUse> memory_use(pid_t pid);

// Raises RLIMIT_NOFILE (soft, and hard when needed and allowed) to at least `needed`;
// children started afterwards inherit it. Throws with the reason when it cannot.
void raise_open_file_limit(std::uint64_t needed);

}  // namespace avspeech::many_displays
