#pragma once
// Runs a real avspeechd for a test: on a free loopback port, on the virtual sink, killed
// (SIGTERM, then waited for) when the guard goes away, whatever the test's outcome. A server
// that does not stop fails the test (~ServerProcess).
#include <string>
#include <vector>

#include <sys/types.h>

namespace avspeech::test {

// The avspeechd under test: this build's, or $AVSPEECH_TEST_DAEMON (to run the tests against
// another build, e.g. to see a regression test fail on the code before its fix).
std::string daemon_path();

// How the process is started, beyond its arguments.
struct Launch {
  unsigned long open_file_limit = 0;    // RLIMIT_NOFILE for the server; 0 = inherited
  std::vector<std::string> environment;  // NAME=value, added to the inherited environment
};

class ServerProcess {
 public:
  // Listens on a free loopback port unless `extra_arguments` has its own --listen.
  explicit ServerProcess(std::vector<std::string> extra_arguments = {}, Launch launch = {});
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  int web_port() const { return web_port_; }  // the browser display's HTTP/WebSocket port
  pid_t pid() const { return pid_; }
  // Sends SIGTERM and returns the exit status (for the clean-shutdown test), or kDidNotStop
  // when it had not stopped 30 s later (it is then killed, after its stacks are printed).
  int terminate();
  static constexpr int kDidNotStop = 1000;
  std::string log() const;  // what it wrote to stderr so far

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  int web_port_ = 0;
  std::string dir_;
};

// Runs a command line through /bin/sh and returns its exit status and standard output.
struct CommandResult {
  int status;
  std::string out;
};
CommandResult run_command(const std::string& command);
// Runs the daemon under test with `arguments` on the virtual sink and a free port, for at most
// 20 s (for options it must refuse at start), with its stderr in `out`.
CommandResult run_daemon_briefly(const std::string& arguments);

// A loopback TCP port that was free a moment ago (for servers that must come back on it).
int free_port();

}  // namespace avspeech::test
