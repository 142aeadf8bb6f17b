#pragma once
// The client's half of the clock exchange as a state machine of times alone (no messages,
// sockets or protobuf), shared by every client: ProtocolClient (protobuf, the CLI, the
// benchmarks) and the display engine (the protocol's JSON, every display). It says when a
// request is due (the first with the hello, then as the estimator asks), hands out each
// request's t1 with a throw-away warm-up before it, and matches replies to requests by t1.
//
// The warm-up, as measured on loopback (docs/benchmarks.md, 2026-12-16): a first send after
// idling reached the server ~40 us later than one right after another, which biased the
// offset by +15 us; so every exchange is preceded by a request in a write of its own, whose
// reply is dropped, and the real one goes down a warm path.
//
// The real request waits for the warm-up's reply (or, should that never come, for
// kWarmUpReplyWait): sent right behind the warm-up, it queued behind it on any link that
// keeps order and delays each packet by its own amount, so its trip out was the longer of
// two delays and its trip back one. Behind the benchmarks' 0-20 ms jitter proxy that biased
// the offset by -0.6 to -0.8 ms (p99 sync error 1.8-2.7 ms; 0.7-1.1 ms without the warm-up).
// After the reply has arrived, nothing of ours is on the link, and the path is still warm.
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>

namespace avspeech {

class ClockExchange {
 public:
  struct Options {
    bool keep = false;     // a first exchange on connecting, then as next_interval says
    bool warm_up = true;   // a throw-away request before each exchange
  };
  explicit ClockExchange(Options options) : options_(options) {}

  // A fresh connection: forgets the last one's requests; with keep, the first exchange is due.
  void connected();
  // One exchange as soon as the transport writes (as well as any kept schedule).
  void exchange_now() { due_ = true; }
  // When tick() is next due (nullopt: nothing scheduled): the kept schedule's next exchange,
  // or the instant a warm-up's reply is given up on.
  std::optional<std::int64_t> next_tick_ns() const;
  void tick(std::int64_t now_ns);
  bool due() const { return due_; }

  struct Request {
    std::int64_t t1 = 0;
    bool warm_up = false;
  };
  // The request to write now, stamped `now_ns`, if one is due: the warm-up first (its own
  // write), then, once its reply is in (answer()) or given up on (tick()), the real one;
  // after a real one, the next exchange is scheduled `next_interval()` later (with keep).
  std::optional<Request> take_due(std::int64_t now_ns, const std::function<std::chrono::nanoseconds()>& next_interval);
  // A reply echoing `t1`: nullopt if it answers no request of ours, else whether it answered
  // a warm-up (whose reply is dropped; the real request is then due). The server answers in
  // order: requests before it are given up.
  std::optional<bool> answer(std::int64_t t1);

  const Options& options() const { return options_; }

 private:
  Options options_;
  bool due_ = false;
  bool warmed_up_ = false;  // the due exchange's warm-up has been handed out
  std::optional<std::int64_t> warm_up_t1_;           // its reply awaited: the real request waits
  std::optional<std::int64_t> warm_up_given_up_ns_;  // until then at the latest
  std::optional<std::int64_t> next_ns_;
  std::deque<Request> unanswered_;  // oldest first; replies overtaken are forgotten
};

}  // namespace avspeech
