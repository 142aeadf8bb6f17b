#include "bench/many_displays/daemon_process.hpp"

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace avspeech::many_displays {

namespace {

std::filesystem::path make_work_dir() {
  char pattern[] = "/tmp/avspeech-many-displays-XXXXXX";
  if (!mkdtemp(pattern)) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
  return pattern;
}

}  // namespace

DaemonProcess::DaemonProcess(const std::string& program, std::vector<std::string> arguments)
    : work_dir_(make_work_dir()), port_file_(work_dir_ / "port"), log_file_(work_dir_ / "avspeechd.log") {
  if (access(program.c_str(), X_OK) != 0)
    throw std::runtime_error("cannot run avspeechd at " + program + " (build it, or pass --daemon PATH)");
  std::vector<std::string> args = {program, "--listen", "127.0.0.1:0", "--port-file", port_file_.string()};
  args.insert(args.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log = log_file_.string();
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    // Only async-signal-safe calls between fork and exec.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    const int err = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = open("/dev/null", O_RDONLY);
    if (err >= 0) dup2(err, STDERR_FILENO);
    if (in >= 0) dup2(in, STDIN_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
}

DaemonProcess::~DaemonProcess() {
  stop();
  std::error_code ignored;
  std::filesystem::remove_all(work_dir_, ignored);
}

std::optional<int> DaemonProcess::port() const {
  std::ifstream in(port_file_);  // written whole and renamed by the daemon: never half a file
  int port = 0;
  if (in >> port && port > 0) return port;
  return std::nullopt;
}

std::optional<int> DaemonProcess::web_port() const {
  std::ifstream in(port_file_);  // one port a line: the TCP listeners', then "web PORT" for each web listener
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string kind;
    int port = 0;
    if (words >> kind >> port && kind == "web" && port > 0) return port;
  }
  return std::nullopt;
}

void DaemonProcess::reaped(int status) {
  pid_ = -1;
  if (WIFEXITED(status))
    exit_reason_ = "exited with status " + std::to_string(WEXITSTATUS(status));
  else if (WIFSIGNALED(status))
    exit_reason_ = std::string("killed by signal ") + strsignal(WTERMSIG(status));
  else
    exit_reason_ = "ended";
}

bool DaemonProcess::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) reaped(status);
  return pid_ > 0;
}

std::string DaemonProcess::stop(std::chrono::milliseconds grace) {
  if (!running()) return exit_reason_;
  kill(pid_, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  while (running() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (running()) {
    kill(pid_, SIGKILL);
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    reaped(status);
    exit_reason_ += " (did not stop within " + std::to_string(grace.count()) + " ms of SIGTERM)";
  }
  return exit_reason_;
}

std::string DaemonProcess::log_tail(std::size_t max_bytes) const {
  std::ifstream in(log_file_);
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  return text.size() > max_bytes ? "..." + text.substr(text.size() - max_bytes) : text;
}

}  // namespace avspeech::many_displays
