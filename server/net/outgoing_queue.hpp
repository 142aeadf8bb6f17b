#pragma once
// What one connection has yet to send, and the bounds on it that keep a client that does
// not read from costing anyone but itself: answers (Results, Errors) and broadcasts count
// against the queue's limit, a joiner's catch-up does not (it must arrive whole), and the
// clock replies wait in front of them all, to be stamped at the moment they are written.
// Answers not yet read past their own limit pause the reading of the client's requests.
// Each Session keeps one, whatever its transport (which differs only in how it writes).
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "server/net/encoded_message.hpp"

namespace avspeech {

class OutgoingQueue {
 public:
  enum class Traffic { reply, broadcast, uncounted };
  struct Limits {
    std::size_t max_queued_bytes = 8 << 20;   // past this the client is dropped
    std::size_t max_reply_backlog = 64 << 10;  // unread answers past which its requests wait
  };
  struct ClockReply {
    std::int64_t t1, t2;  // the request's send time, and when it reached the server
  };

  // `clock_reply_bytes`: what a clock reply takes on this connection's wire.
  OutgoingQueue(Limits limits, std::size_t clock_reply_bytes) : limits_(limits), clock_reply_bytes_(clock_reply_bytes) {}

  // Both return false once the queue is over its bound: the caller drops the client.
  bool push(SharedFrame frame, Traffic traffic);
  bool push_clock_reply(ClockReply reply);

  // The next clock replies, then up to about `max_bytes` of frames (at least one frame when
  // any waits): what one write sends.
  std::deque<ClockReply> take_clock_replies();
  std::vector<SharedFrame> take_frames(std::size_t max_bytes);

  bool empty() const { return frames_.empty() && clock_replies_.empty(); }
  // Reading requests waits while answers pile up unread; it goes on once half are read.
  bool requests_should_wait() const { return reply_backlog() > limits_.max_reply_backlog; }
  bool requests_may_resume() const { return reply_backlog() <= limits_.max_reply_backlog / 2; }
  // Why a client whose queue went over its bound is dropped, for the log.
  std::string overflow_reason() const { return "not reading (" + std::to_string(queued_bytes() / 1024) + " KiB queued)"; }
  std::size_t queued_bytes() const { return frame_bytes_ + clock_replies_.size() * clock_reply_bytes_; }
  void set_clock_reply_bytes(std::size_t bytes) { clock_reply_bytes_ = bytes; }
  void clear();

 private:
  struct Queued {
    SharedFrame frame;
    Traffic traffic;
  };
  std::size_t reply_backlog() const { return reply_bytes_ + clock_replies_.size() * clock_reply_bytes_; }
  bool within_bound() const { return queued_bytes() <= limits_.max_queued_bytes + allowance_; }

  Limits limits_;
  std::size_t clock_reply_bytes_;
  std::deque<ClockReply> clock_replies_;
  std::deque<Queued> frames_;
  std::size_t frame_bytes_ = 0;
  std::size_t reply_bytes_ = 0;
  std::size_t allowance_ = 0;  // uncounted bytes queued since the queue was last within its bound
};

}  // namespace avspeech
