#pragma once
// Running a program with its standard output on a pipe, and finding this program's own path
// to re-run itself in another mode.
#include <string>
#include <vector>

namespace avspeech::bench {

// A child process whose standard output is a pipe; its standard error is ours.
struct Child {
  int pid = -1;
  int out_fd = -1;
};
// Starts `argv` (argv[0] is searched on PATH when it has no slash). Throws on failure.
Child spawn_piped(const std::vector<std::string>& argv);
// Reads the pipe to its end, then waits for the child; returns its exit status (-1 on a signal).
int finish_child(Child& child, std::string& output);

// This program's own path, for re-running itself in another mode.
std::string self_path();

}  // namespace avspeech::bench
