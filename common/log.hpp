#pragma once
// Levelled logging to a stream (stderr by default). Passed to the parts that log; never
// used from the audio callback. Every line is one line: control characters and invalid
// UTF-8 in a message are escaped, so text a peer sent can never forge a line. Messages
// about a peer go through peer(), which limits each peer to a burst and then a trickle, so
// a hostile client cannot flood the log.
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

namespace avspeech {

enum class LogLevel { debug, info, warning, error, off };

std::optional<LogLevel> parse_log_level(std::string_view name);

// `text` with control characters, backslashes and invalid UTF-8 written as escapes
// (\n, \x1b ...), cut after `max_bytes` (marked with "..."): safe to put in a log line.
std::string printable(std::string_view text, std::size_t max_bytes = 4096);

class Logger {
 public:
  struct PeerLimit {
    int burst = 20;                    // lines a peer may cause at once
    std::chrono::milliseconds refill{1000};  // then one more per this
    std::size_t max_peers = 1024;        // peers tracked; the rest share one budget
  };

  explicit Logger(std::string program, LogLevel threshold = LogLevel::info, std::FILE* out = stderr);
  Logger(std::string program, LogLevel threshold, std::FILE* out, PeerLimit limit);

  bool enabled(LogLevel level) const { return level >= threshold_ && threshold_ != LogLevel::off; }
  void log(LogLevel level, std::string_view message);
  void debug(std::string_view m) { log(LogLevel::debug, m); }
  void info(std::string_view m) { log(LogLevel::info, m); }
  void warn(std::string_view m) { log(LogLevel::warning, m); }
  void error(std::string_view m) { log(LogLevel::error, m); }
  // A line caused by `peer` (an address, or a source such as "libprotobuf"), rate-limited
  // per peer; a line after suppressed ones says how many were left out.
  void peer(std::string_view peer, LogLevel level, std::string_view message);

 private:
  void write_line(LogLevel level, std::string_view message);  // mutex held

  struct Budget {
    double tokens = 0;
    std::chrono::steady_clock::time_point refilled;
    std::uint64_t suppressed = 0;
  };

  std::string program_;
  LogLevel threshold_;
  std::FILE* out_;
  PeerLimit limit_;
  std::mutex mutex_;
  std::map<std::string, Budget, std::less<>> budgets_;
};

// While alive, libprotobuf's own log messages (e.g. "String field ... contains invalid UTF-8",
// one per bad message a peer sends) go to `log` at debug level, rate-limited as one peer,
// instead of straight to stderr. libprotobuf has one process-wide handler; so only one
// route may exist at a time.
class ProtobufLogRoute {
 public:
  explicit ProtobufLogRoute(Logger& log);
  ~ProtobufLogRoute();
  ProtobufLogRoute(const ProtobufLogRoute&) = delete;
  ProtobufLogRoute& operator=(const ProtobufLogRoute&) = delete;
};

}  // namespace avspeech
