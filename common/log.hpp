#pragma once
// Levelled logging to a stream (stderr by default). Passed to the parts that log; never
// used from the audio callback.
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

namespace avspeech {

enum class LogLevel { debug, info, warning, error, off };

std::optional<LogLevel> parse_log_level(std::string_view name);

class Logger {
 public:
  explicit Logger(std::string program, LogLevel threshold = LogLevel::info, std::FILE* out = stderr)
      : program_(std::move(program)), threshold_(threshold), out_(out) {}

  bool enabled(LogLevel level) const { return level >= threshold_ && threshold_ != LogLevel::off; }
  void log(LogLevel level, std::string_view message);
  void debug(std::string_view m) { log(LogLevel::debug, m); }
  void info(std::string_view m) { log(LogLevel::info, m); }
  void warn(std::string_view m) { log(LogLevel::warning, m); }
  void error(std::string_view m) { log(LogLevel::error, m); }

 private:
  std::string program_;
  LogLevel threshold_;
  std::FILE* out_;
  std::mutex mutex_;
};

}  // namespace avspeech
