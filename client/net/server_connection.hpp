#pragma once
// A connection to avspeechd for tools and tests: connect, hello, then send messages and
// wait for answers, with timeouts. Blocking; not for a frame loop.
#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/clock_estimator.hpp"
#include "common/framing.hpp"

namespace avspeech {

class ServerConnection {
 public:
  struct Options {
    v1::Role role = v1::ROLE_CONTROL;
    std::string name = "avspeech";
    std::string token;
    WireFormat format = WireFormat::binary;
    std::chrono::milliseconds timeout{5000};
    bool say_hello = true;  // false: connect only (tests that misbehave)
  };

  // Connects to HOST:PORT and says hello; throws std::runtime_error with the server's
  // own reason when it refuses (version, token, connection limit).
  ServerConnection(const std::string& server, Options options);

  const v1::Welcome& welcome() const { return welcome_; }

  void send(const v1::Envelope& message);
  void send_raw(std::string_view bytes);
  // Sends a request with a fresh id; returns the id.
  std::uint64_t send(v1::Request request);
  // The next message, or nullopt after `timeout` without one. Throws when the connection
  // closes or the server sends something unparsable.
  std::optional<v1::Envelope> receive(std::chrono::milliseconds timeout);
  // Waits for the Result or Error answering request `id`; other messages go to `on_other`.
  v1::Envelope await_answer(std::uint64_t id, std::chrono::milliseconds timeout,
                            const std::function<void(const v1::Envelope&)>& on_other = {});
  // One four-timestamp exchange (t1, t4 on this process's steady clock); other messages
  // that arrive meanwhile go to `on_other`.
  std::optional<ClockSample> exchange_clock(std::chrono::milliseconds timeout,
                                            const std::function<void(const v1::Envelope&)>& on_other = {});

 private:
  void write(std::string_view bytes);

  Options options_;
  boost::asio::io_context io_;
  boost::asio::ip::tcp::socket socket_;
  FrameDecoder decoder_;
  std::array<char, 65536> buffer_{};
  v1::Welcome welcome_;
  std::uint64_t next_id_ = 1;
  std::int64_t last_arrival_ns_ = 0;  // when the bytes of the last read reached the socket
};

std::string to_json(const google::protobuf::Message& message);

}  // namespace avspeech
