#pragma once
// Runs a real avspeechd for a test: on a free loopback port, on the virtual sink, killed
// (SIGTERM, then waited for) when the guard goes away, whatever the test's outcome.
#include <string>
#include <vector>

#include <sys/types.h>

namespace avspeech::test {

class ServerProcess {
 public:
  // Listens on a free loopback port unless `extra_arguments` has its own --listen.
  explicit ServerProcess(std::vector<std::string> extra_arguments = {});
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  // Sends SIGTERM and returns the exit status (for the clean-shutdown test).
  int terminate();
  std::string log() const;  // what it wrote to stderr so far

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string dir_;
};

// Runs a command line through /bin/sh and returns its exit status and standard output.
struct CommandResult {
  int status;
  std::string out;
};
CommandResult run_command(const std::string& command);

// A loopback TCP port that was free a moment ago (for servers that must come back on it).
int free_port();

}  // namespace avspeech::test
