#pragma once
// The client side of the avspeech protocol as a state machine fed with bytes and times: it
// says hello, keeps the clock exchange going, matches answers to requests and hands every
// other message on. It has no socket, thread or clock of its own: a transport (client/net/:
// AsyncConnection on an io_context for the display and the benchmarks, the blocking
// ServerConnection for the CLI and the tests) moves the bytes and says what time it is, so
// the same rules run in every client. A byte stream (TCP) carries framed messages (varint
// length or JSON lines); a message transport (WebSocket, client/net/websocket_connection.*)
// carries one message per transport message, unframed: Options::framing says which.
//
// The clock exchange (ClockExchange, clock_exchange.hpp: the warm-up, matching by t1): t1 is
// stamped as the request is handed to the transport (take_output), t4 is the time the
// transport gives with the bytes (the kernel's receive stamp where it has one). A warm-up's
// reply is dropped, a reply to a request this client did not make is passed on.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "avspeech/v1/protocol.pb.h"
#include "client/core/clock_exchange.hpp"
#include "common/clock_estimator.hpp"
#include "common/framing.hpp"

namespace avspeech {

class ProtocolClient {
 public:
  enum class Framing {
    stream,    // received() and take_output(): bytes with the protocol's framing
    messages,  // received_message() and take_messages(): one message each, unframed
  };
  struct Options {
    v1::Role role = v1::ROLE_CONTROL;
    std::string name = "avspeech";
    std::string token;
    WireFormat format = WireFormat::binary;
    bool keep_clock = false;  // exchange clocks: a burst, then as the listener's estimator asks
    // false: no hello, and an Error before a Welcome is a message like any other (a test that
    // says its own hello, or misbehaves on purpose).
    bool handshake = true;
    bool warm_up_clock = true;  // a throw-away request before each exchange (see above)
    Framing framing = Framing::stream;
  };

  // Called from inside received() and take_output(), on the transport's thread.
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
  // keep_clock, the first clock exchange).
  void connected(std::int64_t now_ns);
  // Bytes that arrived at `received_ns` (this host's steady clock, as early as the transport
  // knows it: the kernel's receive stamp where it has one). False once the stream is broken
  // (framing lost, a refusal, data the server should never send); the transport closes then.
  bool received(std::string_view bytes, std::int64_t received_ns);
  // Framing::messages: one whole message, in `format` (a WebSocket text message is JSON, a
  // binary one protobuf). False as for received().
  bool received_message(std::string_view message, WireFormat format, std::int64_t received_ns);

  // The next write: the bytes to write now, with any clock request stamped `now_ns` (t1 as
  // late as the transport can give it). Each call's bytes are one write of their own, made
  // before the next call: a clock exchange takes two (the warm-up, then the real request).
  // Call until has_output() is false. Empty when nothing is waiting.
  std::string take_output(std::int64_t now_ns);
  // Framing::messages: the same, as the messages to write one after another (the next call
  // comes once they are all written).
  std::vector<std::string> take_messages(std::int64_t now_ns);
  bool has_output() const { return !output_.empty() || clock_.due(); }

  // Queues a request with a fresh id; returns the id.
  std::uint64_t request(v1::Request request);
  void send(const v1::Envelope& message);
  // Framing::stream: bytes as they are; Framing::messages: one message as it is.
  void send_raw(std::string_view bytes) { output_.emplace_back(bytes); }
  // One clock exchange as soon as the transport writes (as well as any kept schedule).
  void exchange_clock() { clock_.exchange_now(); }

  // Keeping the clock fed: when tick() is next due (nullopt: nothing scheduled).
  std::optional<std::int64_t> next_tick_ns() const { return clock_.next_tick_ns(); }
  void tick(std::int64_t now_ns) { clock_.tick(now_ns); }

  bool welcomed() const { return welcomed_; }
  const std::string& failure() const { return failure_; }
  const Options& options() const { return options_; }

 private:
  void dispatch(const v1::Envelope& message, std::int64_t received_ns);
  // Adds the clock request that is due, if one is (see take_output).
  void add_due_clock_request(std::int64_t now_ns);
  // True for a reply to one of our requests (a real one's goes to the listener).
  bool take_clock_reply(const v1::ClockReply& reply, std::int64_t received_ns);

  Options options_;
  Listener& listener_;
  FrameDecoder decoder_;
  std::vector<std::string> output_;  // what waits to be written: framed (stream) or one message each
  bool welcomed_ = false;
  ClockExchange clock_;
  std::uint64_t next_request_id_ = 1;
  std::string failure_;
};

// The Hello a client sends first (protocol version, role, name, token).
v1::Envelope hello_message(v1::Role role, const std::string& name, const std::string& token = {});

}  // namespace avspeech
