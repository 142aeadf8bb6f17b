#pragma once
// What the client's asynchronous transports share (AsyncConnection on TCP, WebSocketConnection
// on WebSocket): on a given io_context, a ProtocolClient that says hello and keeps the clock
// (the client's timer), its output written one write at a time, the kernel's receive stamp of
// the read being handled, a lost connection told to the listener and, optionally, reconnection
// with exponential backoff and jitter. A transport adds how to connect, write and read; it
// hands what it reads to protocol(). Everything runs on the io_context's thread; nothing
// blocks.
//
// Its handlers refer to it: destroy it only once its io_context runs no more of them
// (stopped, or run out of work after close()).
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/core/protocol_client.hpp"
#include "client/net/retry_backoff.hpp"
#include "common/host_port.hpp"
#include "common/socket_receive.hpp"

namespace avspeech {

class AsyncLink : ProtocolClient::Listener {
 public:
  using Retry = RetryPolicy;
  struct Options {
    std::string server = "127.0.0.1:5710";  // HOST:PORT, resolved on every connect
    ProtocolClient::Options protocol;
    std::optional<Retry> retry;  // none: a lost connection stays lost
  };

  // Told what becomes of the connection, on the io_context's thread; the protocol's news
  // comes through the ProtocolClient::Listener calls.
  class Listener : public ProtocolClient::Listener {
   public:
    virtual void on_connecting() {}
    // The connection could not be made or was lost; `retry_in`: when it tries again.
    virtual void on_disconnected(const std::string& /*why*/, std::optional<std::chrono::milliseconds> /*retry_in*/) {}
  };

  ~AsyncLink() override = default;  // a transport's destructor calls close()
  AsyncLink(const AsyncLink&) = delete;
  AsyncLink& operator=(const AsyncLink&) = delete;

  void start();
  void close();  // for good: no more handlers, no reconnection
  // Something waits for the connection: a retry that waits for its time is made now, and the
  // backoff starts again from its first wait. Nothing while connected or connecting.
  void hurry();

  // Queued for this connection and written at once; dropped if it is lost before that
  // (a new connection starts with its hello).
  std::uint64_t request(v1::Request request);
  void send(const v1::Envelope& message);

  bool connected() const { return connected_; }
  bool welcomed() const { return connected_ && protocol_.welcomed(); }
  // The read whose messages are being handled (its kernel stamp and read time), for a
  // listener that wants to know when a message arrived.
  const Received& last_receive() const { return last_receive_; }
  // This end's TCP port once connected (0 before): for finding the connection in a capture.
  std::uint16_t local_port() const { return local_port_; }

 protected:
  AsyncLink(boost::asio::io_context& io, Options options, Listener& listener);

  // The transport's part. open(): make the connection to `address`, then call opened()
  // (or fail()). begin_write(): start writing what protocol() has for the next write and
  // call written() when it is done; false when there was nothing to write. shut(): close
  // the socket at once, leaving its handlers nothing to do.
  virtual void open(const HostPort& address, std::uint64_t generation) = 0;
  virtual bool begin_write(std::uint64_t generation) = 0;
  virtual void shut() = 0;

  // A TCP connection to `address` on `socket`, resolving the host unless it is numeric; calls
  // `connected` once it is made (fails the link if it cannot be).
  void connect_tcp(boost::asio::ip::tcp::socket& socket, const HostPort& address, std::uint64_t generation,
                   std::function<void()> connected);
  // The transport is up: the hello goes out and the clock is kept. False if the link was
  // closed meanwhile (the transport should not read then).
  bool opened(std::uint64_t generation);
  // A read's messages have been handed to protocol(): what they called for is written.
  // False if the link was closed or lost meanwhile.
  bool handled(std::uint64_t generation);
  void written(std::uint64_t generation, const boost::system::error_code& ec);
  void fail(const std::string& why);

  // Whether a handler of connection `generation` is still the current connection's.
  bool current(std::uint64_t generation) const { return generation == generation_; }
  std::uint64_t generation() const { return generation_; }
  boost::asio::io_context& io() { return io_; }
  const Options& options() const { return options_; }
  ProtocolClient& protocol() { return protocol_; }
  void set_last_receive(const Received& r) { last_receive_ = r; }

 private:
  void connect();
  void flush();
  void schedule_tick();

  // ProtocolClient::Listener: passed on (a welcome also resets the backoff).
  void on_welcome(const v1::Welcome& welcome) override;
  void on_refused(const v1::Error& error) override { listener_.on_refused(error); }
  void on_clock_sample(const ClockSample& sample) override { listener_.on_clock_sample(sample); }
  void on_message(const v1::Envelope& message) override { listener_.on_message(message); }
  std::chrono::nanoseconds next_clock_interval() override { return listener_.next_clock_interval(); }

  boost::asio::io_context& io_;
  Options options_;
  Listener& listener_;
  ProtocolClient protocol_;
  boost::asio::ip::tcp::resolver resolver_;
  boost::asio::steady_timer clock_timer_;
  boost::asio::steady_timer retry_timer_;
  bool write_pending_ = false;
  bool connected_ = false;
  bool closed_ = false;
  bool retry_waiting_ = false;  // lost, and the retry timer runs
  std::optional<std::int64_t> armed_tick_ns_;  // what the clock timer waits for
  Received last_receive_;
  std::uint16_t local_port_ = 0;
  std::optional<RetryBackoff> backoff_;  // set when options_.retry is
  std::uint64_t generation_ = 0;  // handlers of an earlier connection ignore themselves
};

}  // namespace avspeech
