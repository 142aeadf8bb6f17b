#include "tests/support/private_pulseaudio.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace avspeech::test {

void start_private_pulseaudio() {
  const std::string command =
      std::string("bash '") + AVSPEECH_TEST_SCRIPTS_DIR + "/start-pulseaudio.sh' --print-env 2>&1";
  const CommandResult started = run_command(command);
  std::vector<std::pair<std::string, std::string>> exports;  // its "export VAR=value" lines
  std::string status_lines;
  std::size_t at = 0;
  while (at < started.out.size()) {
    const std::size_t end = std::min(started.out.find('\n', at), started.out.size());
    std::string line = started.out.substr(at, end - at);
    at = end + 1;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.rfind("export ", 0) == 0) {
      const std::string assignment = line.substr(7);
      if (const auto eq = assignment.find('='); eq != std::string::npos)
        exports.emplace_back(assignment.substr(0, eq), assignment.substr(eq + 1));
    } else if (!line.empty()) {
      status_lines += (status_lines.empty() ? "" : " / ") + line;
    }
  }
  if (started.status != 0 || exports.empty())
    skip_test("PulseAudio could not start: " + (status_lines.empty() ? "no output from " + command : status_lines));
  std::printf("%s\n", status_lines.c_str());
  for (const auto& [name, value] : exports) setenv(name.c_str(), value.c_str(), 1);
}

}  // namespace avspeech::test
