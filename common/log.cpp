#include "common/log.hpp"

#include <atomic>
#include <ctime>
#include <stdexcept>

#include <google/protobuf/stubs/logging.h>

#include "common/utf8.hpp"

namespace avspeech {

std::optional<LogLevel> parse_log_level(std::string_view name) {
  if (name == "debug") return LogLevel::debug;
  if (name == "info") return LogLevel::info;
  if (name == "warning" || name == "warn") return LogLevel::warning;
  if (name == "error") return LogLevel::error;
  if (name == "off") return LogLevel::off;
  return std::nullopt;
}

std::string printable(std::string_view text, std::size_t max_bytes) {
  std::string out;
  out.reserve(std::min(text.size(), max_bytes) + 8);
  std::size_t i = 0;
  while (i < text.size()) {
    if (out.size() >= max_bytes) return out + "...";
    const auto c = static_cast<unsigned char>(text[i]);
    char escaped[8];
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7F) {
      std::snprintf(escaped, sizeof escaped, "\\x%02x", c);
      out += escaped;
    } else if (c < 0x80) {
      out += static_cast<char>(c);
    } else {
      // One UTF-8 sequence, whole if valid; otherwise its first byte, escaped.
      const std::size_t length = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : c >= 0xC0 ? 2 : 1;
      const std::string_view sequence = text.substr(i, length);
      if (length > 1 && sequence.size() == length && !utf8::first_invalid_byte(sequence)) {
        out += sequence;
        i += length;
        continue;
      }
      std::snprintf(escaped, sizeof escaped, "\\x%02x", c);
      out += escaped;
    }
    ++i;
  }
  return out;
}

Logger::Logger(std::string program, LogLevel threshold, std::FILE* out)
    : Logger(std::move(program), threshold, out, PeerLimit{}) {}

Logger::Logger(std::string program, LogLevel threshold, std::FILE* out, PeerLimit limit)
    : program_(std::move(program)), threshold_(threshold), out_(out), limit_(limit) {}

void Logger::log(LogLevel level, std::string_view message) {
  if (!enabled(level)) return;
  std::lock_guard lock(mutex_);
  write_line(level, message);
}

void Logger::peer(std::string_view peer, LogLevel level, std::string_view message) {
  if (!enabled(level)) return;
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard lock(mutex_);
  auto it = budgets_.find(peer);
  if (it == budgets_.end()) {
    if (budgets_.size() >= limit_.max_peers) {
      // Forget peers whose budget is full again; if none, everyone new shares one budget.
      for (auto b = budgets_.begin(); b != budgets_.end();) {
        const double refilled = b->second.tokens + static_cast<double>((now - b->second.refilled) / limit_.refill);
        b = refilled >= limit_.burst && b->second.suppressed == 0 ? budgets_.erase(b) : std::next(b);
      }
    }
    const std::string key = budgets_.size() < limit_.max_peers ? std::string(peer) : std::string("(other peers)");
    it = budgets_.try_emplace(key, Budget{static_cast<double>(limit_.burst), now, 0}).first;
  }
  Budget& b = it->second;
  const auto steps = (now - b.refilled) / limit_.refill;
  if (steps > 0) {
    b.tokens = std::min<double>(limit_.burst, b.tokens + static_cast<double>(steps));
    b.refilled += steps * limit_.refill;
  }
  if (b.tokens < 1) {
    ++b.suppressed;
    return;
  }
  b.tokens -= 1;
  if (b.suppressed > 0) {
    write_line(level, "(" + std::to_string(b.suppressed) + " more lines about " + std::string(peer) +
                          " left out) " + std::string(message));
    b.suppressed = 0;
    return;
  }
  write_line(level, message);
}

void Logger::write_line(LogLevel level, std::string_view message) {
  static constexpr const char* names[] = {"debug", "info", "warning", "error"};
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &utc);
  const std::string text = printable(message);
  std::fprintf(out_, "%s.%03dZ %s %s: %s\n", stamp, static_cast<int>(ms), program_.c_str(),
               names[static_cast<int>(level)], text.c_str());
  std::fflush(out_);
}

namespace {

// libprotobuf's handler is a plain function: it reaches the logger through this pointer,
// set only while a ProtobufLogRoute lives.
std::atomic<Logger*> protobuf_log_target{nullptr};
google::protobuf::LogHandler* protobuf_previous_handler = nullptr;  // restored when the route ends

void route_protobuf_message(google::protobuf::LogLevel level, const char* file, int line, const std::string& message) {
  Logger* log = protobuf_log_target.load();
  if (!log) return;
  const LogLevel ours = level >= google::protobuf::LOGLEVEL_FATAL ? LogLevel::error : LogLevel::debug;
  log->peer("libprotobuf", ours, std::string("libprotobuf ") + file + ":" + std::to_string(line) + ": " + message);
}

}  // namespace

ProtobufLogRoute::ProtobufLogRoute(Logger& log) {
  Logger* expected = nullptr;
  if (!protobuf_log_target.compare_exchange_strong(expected, &log))
    throw std::logic_error("libprotobuf's log is already routed");
  protobuf_previous_handler = google::protobuf::SetLogHandler(&route_protobuf_message);
}

ProtobufLogRoute::~ProtobufLogRoute() {
  google::protobuf::SetLogHandler(protobuf_previous_handler);
  protobuf_log_target.store(nullptr);
}

}  // namespace avspeech
