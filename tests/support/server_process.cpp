#include "tests/support/server_process.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "tests/support/hang_watchdog.hpp"

namespace avspeech::test {

std::string daemon_path() {
  const char* other = std::getenv("AVSPEECH_TEST_DAEMON");
  return other && *other ? other : AVSPEECH_DAEMON;
}

ServerProcess::ServerProcess(std::vector<std::string> extra, Launch launch) {
  char pattern[] = "/tmp/avspeechd-test-XXXXXX";
  if (!mkdtemp(pattern)) throw std::runtime_error("mkdtemp failed");
  dir_ = pattern;
  const std::string port_file = dir_ + "/port";
  std::vector<std::string> args = {daemon_path(), "--port-file", port_file, "--log-level", "debug"};
  if (std::find(extra.begin(), extra.end(), "--output") == extra.end()) {
    args.push_back("--output");
    args.push_back("virtual");
  }
  if (std::find(extra.begin(), extra.end(), "--listen") == extra.end()) {
    args.push_back("--listen");
    args.push_back("127.0.0.1:0");
  }
  if (std::find(extra.begin(), extra.end(), "--web-listen") == extra.end()) {
    args.push_back("--web-listen");
    args.push_back("127.0.0.1:0");
  }
  args.insert(args.end(), extra.begin(), extra.end());
  pid_ = fork();
  if (pid_ == 0) {
    const std::string log = dir_ + "/stderr";
    std::freopen(log.c_str(), "w", stderr);
    if (launch.open_file_limit > 0) {
      const rlimit limit{launch.open_file_limit, launch.open_file_limit};
      setrlimit(RLIMIT_NOFILE, &limit);
    }
    for (auto& variable : launch.environment) putenv(variable.data());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  for (int i = 0; i < 500 && port_ == 0; ++i) {
    std::ifstream in(port_file);
    int port = 0;
    if (in >> port) {
      port_ = port;
      for (std::string word; in >> word;)
        if (word == "web") in >> web_port_;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  if (port_ == 0) throw std::runtime_error("avspeechd did not start: " + log());
}

int ServerProcess::terminate() {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGTERM);
  int status = 0;
  // A server that does not stop is a failure of its own, shown with where it is stuck, not
  // a test that hangs until CTest's timeout.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  pid_t done = 0;
  while ((done = waitpid(pid_, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (done == 0) {
    std::fprintf(stderr, "avspeechd (%d) did not stop within 30 s of SIGTERM; its log:\n%s\n", static_cast<int>(pid_),
                 log().c_str());
    print_stacks(pid_);
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return kDidNotStop;
  }
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

ServerProcess::~ServerProcess() {
  if (terminate() == kDidNotStop) FAIL_CHECK("avspeechd did not stop within 30 s of SIGTERM (its stacks above)");
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

std::string ServerProcess::log() const {
  std::ifstream in(dir_ + "/stderr");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof address;
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

CommandResult run_command(const std::string& command) {
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, ""};
  std::string out;
  std::array<char, 4096> buffer{};
  while (std::size_t n = std::fread(buffer.data(), 1, buffer.size(), pipe)) out.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

CommandResult run_daemon_briefly(const std::string& arguments) {
  return run_command("timeout 20 " + daemon_path() + " " + arguments + " --output virtual --listen 127.0.0.1:0 2>&1");
}

}  // namespace avspeech::test
