#include "tests/support/hang_watchdog.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include <unistd.h>

namespace avspeech::test {

namespace {

// `pid`'s descendants, parents before their children (from /proc/PID/task/TID/children).
void add_descendants(pid_t pid, std::vector<pid_t>& out) {
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream children(task.path() / "children");
    for (pid_t child; children >> child;) {
      out.push_back(child);
      add_descendants(child, out);
    }
  }
}

std::string command_line(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline");
  std::string line, part;
  while (std::getline(in, part, '\0')) line += (line.empty() ? "" : " ") + part;
  return line;
}

}  // namespace

void print_stacks(pid_t pid) {
  std::fprintf(stderr, "the stacks of %d (%s):\n", static_cast<int>(pid), command_line(pid).c_str());
  std::fflush(stderr);
  const std::string gdb = "gdb -batch -nx -ex 'set pagination off' -ex 'thread apply all bt 40' -p " +
                          std::to_string(pid) + " 2>&1 | grep -v '^\\[New LWP' 1>&2";
  if (std::system(gdb.c_str()) != 0) std::fprintf(stderr, "(gdb could not show them)\n");
}

HangWatchdog::HangWatchdog(std::chrono::seconds after)
    : thread_([this, deadline = std::chrono::steady_clock::now() + after] { watch(deadline); }) {}

HangWatchdog::~HangWatchdog() {
  {
    const std::lock_guard lock(mutex_);
    finished_ = true;
  }
  woken_.notify_all();
  thread_.join();
}

void HangWatchdog::running(std::string where) {
  const std::lock_guard lock(mutex_);
  running_ = std::move(where);
}

void HangWatchdog::watch(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  if (woken_.wait_until(lock, deadline, [this] { return finished_; })) return;
  lock.unlock();
  report_and_exit();
}

void HangWatchdog::report_and_exit() {
  std::string where;
  {
    const std::lock_guard lock(mutex_);
    where = running_;
  }
  std::fprintf(stderr, "\nhang watchdog: the program is about to reach its CTest timeout; still running: %s\n",
               where.c_str());
  std::vector<pid_t> descendants;
  add_descendants(getpid(), descendants);
  print_stacks(getpid());
  for (const pid_t pid : descendants) print_stacks(pid);
  // Whatever it started would outlive it (a server still holding its port).
  for (auto it = descendants.rbegin(); it != descendants.rend(); ++it) kill(*it, SIGKILL);
  std::fprintf(stderr, "hang watchdog: %s hung\n", where.c_str());
  std::fflush(nullptr);
  std::_Exit(3);
}

}  // namespace avspeech::test
