#pragma once
// A connection to avspeechd on a given io_context, beside the client core: it resolves and
// connects, lets its ProtocolClient say hello and keep the clock (the client's timer), writes
// what the ProtocolClient has, one write at a time, and reads with the kernel's receive
// stamps, so t4 of a clock reply (and the arrival of any message) is when the bytes reached
// the socket, not when this thread got round to them. Optionally it reconnects with
// exponential backoff and jitter. Everything runs on the io_context's thread; nothing
// blocks. The display's link, the benchmarks' light displays and their control connection
// all use it.
//
// Its handlers refer to it: destroy it only once its io_context runs no more of them
// (stopped, or run out of work after close()).
#include <chrono>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/core/protocol_client.hpp"
#include "common/socket_receive.hpp"

namespace avspeech {

class AsyncConnection : ProtocolClient::Listener {
 public:
  struct Retry {
    std::chrono::milliseconds first{250};
    std::chrono::milliseconds max{5000};
    // Each wait is the backoff times a random factor in [1 - jitter, 1 + jitter], so that
    // many displays of one restarted server do not all reconnect in the same instant.
    double jitter = 0.2;
  };
  struct Options {
    std::string server = "127.0.0.1:5710";  // HOST:PORT, resolved on every connect
    ProtocolClient::Options protocol;
    std::optional<Retry> retry;  // none: a lost connection stays lost
    // A read buffer shared by the connections of one thread (each uses it only within its
    // own handler); empty: one of its own.
    std::span<char> read_buffer;
  };

  // Told what becomes of the connection, on the io_context's thread; the protocol's news
  // comes through the ProtocolClient::Listener calls.
  class Listener : public ProtocolClient::Listener {
   public:
    virtual void on_connecting() {}
    // The connection could not be made or was lost; `retry_in`: when it tries again.
    virtual void on_disconnected(const std::string& /*why*/, std::optional<std::chrono::milliseconds> /*retry_in*/) {}
  };

  AsyncConnection(boost::asio::io_context& io, Options options, Listener& listener);
  ~AsyncConnection();
  AsyncConnection(const AsyncConnection&) = delete;
  AsyncConnection& operator=(const AsyncConnection&) = delete;

  void start();
  void close();  // for good: no more handlers, no reconnection

  // Queued for this connection and written at once; dropped if it is lost before that
  // (a new connection starts with its hello).
  std::uint64_t request(v1::Request request);
  void send(const v1::Envelope& message);

  bool connected() const { return connected_; }
  bool welcomed() const { return connected_ && protocol_.welcomed(); }
  // The read whose messages are being handled (its kernel stamp and read time), for a
  // listener that wants to know when a message arrived.
  const Received& last_receive() const { return last_receive_; }

 private:
  void connect();
  void on_connected(std::uint64_t generation);
  void wait_readable();
  void on_readable(std::uint64_t generation);
  void flush();
  void schedule_tick();
  void fail(const std::string& why);
  std::span<char> buffer() { return options_.read_buffer.empty() ? std::span<char>(own_buffer_) : options_.read_buffer; }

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
  boost::asio::ip::tcp::socket socket_;
  boost::asio::steady_timer clock_timer_;
  boost::asio::steady_timer retry_timer_;
  std::vector<char> own_buffer_;
  std::string writing_;  // the bytes of the write in progress
  bool write_pending_ = false;
  bool connected_ = false;
  bool closed_ = false;
  std::optional<std::int64_t> armed_tick_ns_;  // what the clock timer waits for
  Received last_receive_;
  std::chrono::milliseconds backoff_{0};
  std::mt19937 jitter_;
  std::uint64_t generation_ = 0;  // handlers of an earlier connection ignore themselves
};

}  // namespace avspeech
