#pragma once
// The avspeechd under test, as a child process: started on a port the OS chooses (it writes
// the port to a file), its log kept in a file of a temporary directory, and shut down
// (SIGTERM, wait; SIGKILL if it hangs) when this object goes away, whatever way the
// benchmark ends; the kernel sends it SIGTERM too if this process dies without cleaning up.
#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace avspeech::many_displays {

class DaemonProcess {
 public:
  // Starts `program` with `arguments` plus --listen 127.0.0.1:0 --port-file F. Throws when
  // it cannot be started.
  DaemonProcess(const std::string& program, std::vector<std::string> arguments);
  ~DaemonProcess();
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  pid_t pid() const { return pid_; }
  // The port it listens on, once it has written it.
  std::optional<int> port() const;
  // The web listener's port (when started with --web-listen), once it has written it.
  std::optional<int> web_port() const;
  // False once it has exited (reaped here; the reason is in exit_reason()).
  bool running();
  std::string exit_reason() const { return exit_reason_; }
  // SIGTERM, then waits up to `grace` (SIGKILL after that). Returns the exit reason.
  std::string stop(std::chrono::milliseconds grace = std::chrono::milliseconds(5000));
  // The end of what it logged.
  std::string log_tail(std::size_t max_bytes = 4000) const;

 private:
  void reaped(int status);

  pid_t pid_ = -1;
  std::filesystem::path work_dir_;
  std::filesystem::path port_file_;
  std::filesystem::path log_file_;
  std::string exit_reason_;
};

}  // namespace avspeech::many_displays
