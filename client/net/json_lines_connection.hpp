#pragma once
// A TCP connection to avspeechd carrying the protocol's JSON lines (docs/protocol.md 2.2) for
// a host that speaks the protocol through the display engine (client/engine/): it moves whole
// messages, each with its receive stamp, and knows nothing of what they say. It connects
// (resolving the host unless it is numeric), reads with the kernel's receive stamps, so that
// a message's arrival (t4 of a clock reply) is when its last bytes reached the socket, writes
// one message per write as the host hands them out, wakes the host when it asks to be woken,
// and reconnects with exponential backoff and jitter. Everything runs on the given
// io_context's thread; nothing blocks.
//
// Its handlers refer to it: destroy it only once its io_context runs no more of them
// (stopped, or run out of work after close()).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/net/retry_backoff.hpp"

namespace avspeech {

class JsonLinesConnection {
 public:
  // The protocol's side, called on the io_context's thread.
  class Host {
   public:
    virtual ~Host() = default;
    virtual void on_connecting() {}
    virtual void on_open(std::int64_t now_ns) = 0;
    // One message (a line without its newline) that arrived at `received_ns`; false closes
    // the connection (the protocol failed: a refusal, a client's message).
    virtual bool on_message(std::string_view message, std::int64_t received_ns) = 0;
    // The next message to write now; nullopt when none is due.
    virtual std::optional<std::string> take_message(std::int64_t now_ns) = 0;
    // When take_message() next has one (INT64_MIN: now; INT64_MAX: not before news).
    virtual std::int64_t next_wake_ns() = 0;
    virtual void on_disconnected(const std::string& /*why*/, std::optional<std::chrono::milliseconds> /*retry_in*/) {}
  };
  struct Options {
    std::string server = "127.0.0.1:5710";  // HOST:PORT, resolved on every connect
    RetryPolicy retry;
  };

  JsonLinesConnection(boost::asio::io_context& io, Options options, Host& host);
  ~JsonLinesConnection() { close(); }
  JsonLinesConnection(const JsonLinesConnection&) = delete;
  JsonLinesConnection& operator=(const JsonLinesConnection&) = delete;

  void start();
  void close();  // for good: no more handlers, no reconnection
  // The host has something new to write (a request): written as soon as the socket is free.
  void flush();
  // A welcome came: the next loss waits the first backoff again.
  void reset_backoff() { backoff_.reset(); }

 private:
  void connect();
  void on_connected(std::uint64_t generation);
  void wait_readable();
  void on_readable(std::uint64_t generation);
  void written(std::uint64_t generation, const boost::system::error_code& ec);
  void arm_wake();
  void fail(const std::string& why);
  bool current(std::uint64_t generation) const { return generation == generation_; }

  boost::asio::io_context& io_;
  Options options_;
  Host& host_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::ip::tcp::resolver resolver_;
  boost::asio::steady_timer wake_timer_;
  boost::asio::steady_timer retry_timer_;
  std::vector<char> read_buffer_;
  std::string partial_;  // the start of a line not yet ended
  std::string writing_;
  bool connected_ = false;
  bool write_pending_ = false;
  bool closed_ = false;
  std::optional<std::int64_t> armed_wake_ns_;
  RetryBackoff backoff_;
  std::uint64_t generation_ = 0;  // handlers of an earlier connection ignore themselves
};

}  // namespace avspeech
