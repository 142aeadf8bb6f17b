#pragma once
// A control connection to avspeechd for the command-line tool: connect, hello, then send
// requests and wait for their answers and events. Blocking, with timeouts.
#include <chrono>
#include <optional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/framing.hpp"

namespace avspeech::cli {

class RemoteConnection {
 public:
  // Connects to HOST:PORT and says hello; throws std::runtime_error with the server's
  // own reason when it refuses (version, token, connection limit).
  RemoteConnection(const std::string& server, const std::string& token, const std::string& client_name,
                   std::chrono::milliseconds timeout);

  const v1::Welcome& welcome() const { return welcome_; }

  // Sends a request with a fresh id; returns the id.
  std::uint64_t send(v1::Request request);
  // The next message, or nullopt after `timeout` without one. Throws when the connection closes.
  std::optional<v1::Envelope> receive(std::chrono::milliseconds timeout);
  // Waits for the Result or Error that answers request `id`; other messages are passed to
  // `on_other` (events that arrive meanwhile).
  v1::Envelope await_answer(std::uint64_t id, std::chrono::milliseconds timeout,
                            const std::function<void(const v1::Envelope&)>& on_other = {});

 private:
  void write(const v1::Envelope& message);

  boost::asio::io_context io_;
  boost::asio::ip::tcp::socket socket_;
  FrameDecoder decoder_;
  std::array<char, 65536> buffer_{};
  v1::Welcome welcome_;
  std::uint64_t next_id_ = 1;
  std::chrono::milliseconds timeout_;
};

std::string to_json(const google::protobuf::Message& message);

}  // namespace avspeech::cli
