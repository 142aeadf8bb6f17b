#pragma once
// The CPUs this process may run on, and pinning this process (and the threads it starts
// later) to one of them.
#include <vector>

namespace avspeech::bench {

std::vector<int> allowed_cpus();
bool pin_to_cpu(int cpu);

}  // namespace avspeech::bench
