#pragma once
// What a connection may make the server wait for, and how long (SessionLimits): a hello,
// a frame it has begun, a write it does not read, the last words before a close. Each
// Session (TCP or WebSocket) keeps one of these and arms one timer from it.
#include <chrono>
#include <optional>
#include <string>

#include "common/log.hpp"

namespace avspeech {

struct SessionLimits {
  std::size_t max_message_bytes = 2 << 20;    // incoming, once admitted
  std::size_t max_hello_bytes = 4 << 10;      // incoming, before the hello is accepted
  std::size_t max_queued_bytes = 8 << 20;     // outgoing, before the client is dropped
  std::size_t max_reply_backlog = 64 << 10;   // unread answers past which its requests wait
  // The kernel's send buffer per connection (0: the kernel's own, which on loopback grows to
  // 4 MiB): what a client that stops reading holds before its queue above starts to fill.
  std::size_t kernel_send_buffer_bytes = 256 << 10;
  std::chrono::milliseconds hello_timeout{10000};  // from connect to an accepted hello
  std::chrono::milliseconds frame_timeout{30000};  // to finish a frame once begun, either way
  std::chrono::milliseconds close_timeout{2000};   // to flush the last words before closing
};

class ConnectionDeadlines {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Expired { none, closing, hello, frame, write };

  explicit ConnectionDeadlines(Clock::time_point connected_at) : connected_at_(connected_at) {}

  void admitted() { admitted_ = true; }
  void frame_begun(Clock::time_point at) { if (!partial_since_) partial_since_ = at; }
  void frame_done() { partial_since_.reset(); }
  bool frame_pending() const { return partial_since_.has_value(); }
  void write_begun(Clock::time_point at) { write_since_ = at; }
  void write_done() { write_since_.reset(); }
  void closing(Clock::time_point at) { if (!closing_since_) closing_since_ = at; }

  // The earliest deadline still to come, if any.
  std::optional<Clock::time_point> next(const SessionLimits& limits) const;
  // The deadline that has passed at `now`, in the order they matter.
  Expired expired(Clock::time_point now, const SessionLimits& limits) const;

 private:
  Clock::time_point connected_at_;
  bool admitted_ = false;
  std::optional<Clock::time_point> partial_since_;  // a frame begun and not finished
  std::optional<Clock::time_point> write_since_;    // the write in progress began
  std::optional<Clock::time_point> closing_since_;
};

// Why a connection whose deadline passed is dropped, for its log line: none for `none` and
// `closing` (a closing connection is closed, not dropped).
struct DeadlineDrop {
  LogLevel level;
  std::string why;
};
std::optional<DeadlineDrop> deadline_drop(ConnectionDeadlines::Expired expired, const SessionLimits& limits);

}  // namespace avspeech
