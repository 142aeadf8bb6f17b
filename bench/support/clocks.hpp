#pragma once
// The clocks benchmarks time with: the steady clock (the server's clock) and this process's
// CPU time, in nanoseconds.
#include <cstdint>
#include <ctime>

namespace avspeech::bench {

std::int64_t wall_ns();
std::int64_t process_cpu_ns();
// Any POSIX clock (CLOCK_REALTIME, ...), for stamps the kernel gives on other clocks.
std::int64_t clock_ns(clockid_t clock);

}  // namespace avspeech::bench
