#pragma once
// A test program that hangs is killed by CTest at its TIMEOUT, and CTest then prints only
// "Timeout": nothing says which test case hung, or where. So shortly before that timeout
// the watchdog prints the test case and section that are running and every thread's stack,
// of the test program and of each process it started (avspeechd, a display, python), with
// gdb; then it kills those processes and exits with a failure.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include <sys/types.h>

namespace avspeech::test {

// Every thread's stack of process `pid`, printed to stderr (by gdb, when it can).
void print_stacks(pid_t pid);

class HangWatchdog {
 public:
  // Fires `after` this object is made (the program's start), unless destroyed first.
  explicit HangWatchdog(std::chrono::seconds after);
  ~HangWatchdog();
  HangWatchdog(const HangWatchdog&) = delete;
  HangWatchdog& operator=(const HangWatchdog&) = delete;

  // What is running now ("test case / section / section"), for the report.
  void running(std::string where);

 private:
  void watch(std::chrono::steady_clock::time_point deadline);
  void report_and_exit();

  std::mutex mutex_;
  std::condition_variable woken_;
  bool finished_ = false;
  std::string running_;
  std::thread thread_;
};

}  // namespace avspeech::test
