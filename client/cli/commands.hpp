#pragma once
#include <string>
#include <vector>

namespace avspeech::cli {

// Each returns the process's exit status: 0 worked, 1 failed, 2 bad usage.
int speak_command(const std::vector<std::string>& args);
int render_command(const std::vector<std::string>& args);
int voices_command(const std::vector<std::string>& args);

}  // namespace avspeech::cli
