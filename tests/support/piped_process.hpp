#pragma once
// A program run for a test with its standard input a pipe that the test writes to, slowly if
// it likes (a chat tool's pace: a few bytes, a pause), and its output kept in files.
#include <chrono>
#include <string>
#include <string_view>
#include <vector>

#include <sys/types.h>

namespace avspeech::test {

class PipedProcess {
 public:
  // Starts argv[0] (a path) with `argv`.
  explicit PipedProcess(std::vector<std::string> argv);
  // Kills it if it still runs, and removes its files.
  ~PipedProcess();
  PipedProcess(const PipedProcess&) = delete;
  PipedProcess& operator=(const PipedProcess&) = delete;

  // Writes `bytes` to its standard input; false once it has stopped reading.
  bool write(std::string_view bytes);
  // Writes `bytes` in pieces of `piece` bytes, `pause` apart.
  bool trickle(std::string_view bytes, std::size_t piece, std::chrono::milliseconds pause);
  // The end of its input.
  void close_input();
  // Waits until it exits, at most `limit` (then kills it): its exit status, or -1.
  int wait(std::chrono::milliseconds limit);

  std::string out() const;  // its standard output so far
  std::string err() const;  // its standard error so far

 private:
  pid_t pid_ = -1;
  int input_ = -1;
  std::string dir_;
};

}  // namespace avspeech::test
