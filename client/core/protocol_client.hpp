#pragma once
// The client side of the avspeech protocol as a state machine fed with bytes and times: it
// says hello, keeps the clock exchange going, matches answers to requests and hands every
// other message on. It has no socket, thread or clock of its own: a transport (client/net/:
// Asio with reconnection for the display and the benchmarks, blocking for the CLI) moves
// the bytes and says what time it is, so the same rules run in every client.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "avspeech/v1/protocol.pb.h"
#include "common/clock_estimator.hpp"
#include "common/framing.hpp"

namespace avspeech {

class ProtocolClient {
 public:
  struct Options {
    v1::Role role = v1::ROLE_CONTROL;
    std::string name = "avspeech";
    std::string token;
    WireFormat format = WireFormat::binary;
    bool keep_clock = false;  // exchange clocks: a burst, then as the listener's estimator asks
  };

  // Called from inside received() and tick(), on the transport's thread.
  class Listener {
   public:
    virtual ~Listener() = default;
    virtual void on_welcome(const v1::Welcome&) {}
    // The hello was refused (version, role, token, connection limit): the server closes.
    virtual void on_refused(const v1::Error&) {}
    virtual void on_clock_sample(const ClockSample&) {}
    // Everything else: Results and Errors, timelines, anchors, expressions, events.
    virtual void on_message(const v1::Envelope&) {}
    // How long after this exchange to start the next (the estimator knows: ClockEstimator).
    virtual std::chrono::nanoseconds next_clock_interval() { return std::chrono::seconds(1); }
  };

  ProtocolClient(Options options, Listener& listener);

  // A fresh connection: forgets the last one's state and queues the hello (and, with
  // keep_clock, the first clock request).
  void connected(std::int64_t now_ns);
  // Bytes that arrived at `received_ns` (this host's steady clock, as early as the transport
  // knows it: the kernel's receive stamp where it has one). False once the stream is broken
  // (framing lost, or data the server should never send); the transport closes then.
  bool received(std::string_view bytes, std::int64_t received_ns);
  // The bytes to write now, with any clock request stamped `now_ns` (t1 as late as the
  // transport can give it). Empty when nothing is waiting.
  std::string take_output(std::int64_t now_ns);
  bool has_output() const { return !output_.empty() || clock_due_; }

  // Queues a request with a fresh id; returns the id.
  std::uint64_t request(v1::Request request);
  void send(const v1::Envelope& message);

  // Keeping the clock fed: when tick() is next due (nullopt: nothing scheduled).
  std::optional<std::int64_t> next_tick_ns() const { return next_clock_ns_; }
  void tick(std::int64_t now_ns);

  bool welcomed() const { return welcomed_; }
  const std::string& failure() const { return failure_; }
  const Options& options() const { return options_; }

 private:
  void dispatch(const v1::Envelope& message, std::int64_t received_ns);

  Options options_;
  Listener& listener_;
  FrameDecoder decoder_;
  std::string output_;
  bool welcomed_ = false;
  bool clock_due_ = false;                   // a clock request waits for take_output()
  std::optional<std::int64_t> next_clock_ns_;
  std::uint64_t next_request_id_ = 1;
  std::string failure_;
};

}  // namespace avspeech
