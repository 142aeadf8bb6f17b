#pragma once
// A blocking connection to avspeechd for tools and tests, beside the client core: connect,
// hello (through ProtocolClient), then send messages and wait for answers, with timeouts.
// Reads take the kernel's receive stamps, so a clock exchange here is as exact as a
// display's (the same ProtocolClient stamps t1 and warms the path up). Not for a frame loop.
#include <array>
#include <chrono>
#include <deque>
#include <functional>
#include <optional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/core/protocol_client.hpp"
#include "common/clock_estimator.hpp"

namespace avspeech {

class ServerConnection : ProtocolClient::Listener {
 public:
  struct Options {
    v1::Role role = v1::ROLE_CONTROL;
    std::string name = "avspeech";
    std::string token;
    WireFormat format = WireFormat::binary;
    std::chrono::milliseconds timeout{5000};
    // false: connect only; every message, the Welcome and Errors included, comes out of
    // receive() (tests that say their own hello or misbehave).
    bool say_hello = true;
    // Each clock exchange preceded by a warm-up (client/core/clock_exchange.hpp).
    bool warm_up_clock = true;
  };

  // Connects to HOST:PORT and says hello; throws std::runtime_error with the server's
  // own reason when it refuses (version, token, connection limit).
  ServerConnection(const std::string& server, Options options);
  ServerConnection(ServerConnection&&) = delete;

  const v1::Welcome& welcome() const { return welcome_; }

  void send(const v1::Envelope& message);
  void send_raw(std::string_view bytes);
  // Sends a request with a fresh id; returns the id.
  std::uint64_t send(v1::Request request);
  // The next message, or nullopt after `timeout` without one. Throws when the connection
  // closes or the server sends something unparsable.
  std::optional<v1::Envelope> receive(std::chrono::milliseconds timeout);
  // For waiting on this connection beside other files (poll(2)): messages may come when its
  // socket is readable, or without reading when has_pending().
  int native_handle() { return socket_.native_handle(); }
  bool has_pending() const { return !inbox_.empty(); }
  // Waits for the Result or Error answering request `id`; other messages go to `on_other`.
  v1::Envelope await_answer(std::uint64_t id, std::chrono::milliseconds timeout,
                            const std::function<void(const v1::Envelope&)>& on_other = {});
  // One four-timestamp exchange (t1, t4 on this process's steady clock, t4 the kernel's
  // receive stamp); other messages that arrive meanwhile go to `on_other`.
  std::optional<ClockSample> exchange_clock(std::chrono::milliseconds timeout,
                                            const std::function<void(const v1::Envelope&)>& on_other = {});

 private:
  using Deadline = std::chrono::steady_clock::time_point;
  void flush();
  // Reads once, waiting until `deadline`; false if nothing came by then.
  bool read_until(Deadline deadline);

  void on_welcome(const v1::Welcome& welcome) override { welcome_ = welcome; }
  void on_refused(const v1::Error& error) override { refusal_ = error; }
  void on_clock_sample(const ClockSample& sample) override { samples_.push_back(sample); }
  void on_message(const v1::Envelope& message) override { inbox_.push_back(message); }

  Options options_;
  boost::asio::io_context io_;
  boost::asio::ip::tcp::socket socket_;
  ProtocolClient protocol_;
  std::array<char, 65536> buffer_{};
  v1::Welcome welcome_;
  std::optional<v1::Error> refusal_;
  std::deque<v1::Envelope> inbox_;
  std::deque<ClockSample> samples_;
};

std::string to_json(const google::protobuf::Message& message);

}  // namespace avspeech
