#pragma once
// The benchmark's control connection, on the same io_context as the displays: the client
// core's AsyncConnection (hello as a control client), with the messages it receives kept in
// order and awaited as coroutines with deadlines.
#include <chrono>
#include <cstdint>
#include <deque>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/awaitable.hpp>

#include "client/net/async_connection.hpp"

namespace avspeech::many_displays {

class ControlLink : AsyncConnection::Listener {
 public:
  using Deadline = std::chrono::steady_clock::time_point;

  explicit ControlLink(boost::asio::io_context& io, std::string token = {});

  // Connects and says hello as a control client; throws unless welcomed by `deadline`.
  boost::asio::awaitable<void> connect(boost::asio::ip::tcp::endpoint server, Deadline deadline);
  // Queues the message for the connection (it is written at once).
  boost::asio::awaitable<void> send(const v1::Envelope& message);
  // The next message; throws on a timeout, a lost connection or bad data.
  boost::asio::awaitable<v1::Envelope> receive(Deadline deadline);
  void close();

 private:
  // AsyncConnection::Listener: the news wakes a waiting receive().
  void on_welcome(const v1::Welcome&) override { wake_.cancel(); }
  void on_refused(const v1::Error& error) override { refusal_ = error.message(); }
  void on_message(const v1::Envelope& message) override;
  void on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds>) override;
  // Waits until there is news or `deadline` passes; false at the deadline.
  boost::asio::awaitable<bool> wait(Deadline deadline);

  boost::asio::io_context& io_;
  std::string token_;
  std::unique_ptr<AsyncConnection> connection_;
  boost::asio::steady_timer wake_;  // a receive() waits on it; news cancels it
  std::deque<v1::Envelope> inbox_;
  std::string lost_;
  std::string refusal_;
};

}  // namespace avspeech::many_displays
