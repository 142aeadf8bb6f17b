#pragma once
// The benchmark's control connection, on the same io_context as the displays: hello, speak,
// and the Results and UtteranceEvents that come back, awaited as coroutines with deadlines.
#include <array>
#include <chrono>
#include <cstdint>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/awaitable.hpp>

#include "common/framing.hpp"

namespace avspeech::many_displays {

class ControlLink {
 public:
  using Deadline = std::chrono::steady_clock::time_point;

  explicit ControlLink(boost::asio::io_context& io, std::string token = {});

  // Connects and says hello as a control client; throws unless welcomed by `deadline`.
  boost::asio::awaitable<void> connect(boost::asio::ip::tcp::endpoint server, Deadline deadline);
  boost::asio::awaitable<void> send(const v1::Envelope& message);
  // The next message; throws on a timeout, a lost connection or bad data.
  boost::asio::awaitable<v1::Envelope> receive(Deadline deadline);
  void close();

 private:
  // Cancels the socket's operations at `deadline`, so that an await cannot hang.
  void arm(Deadline deadline);

  boost::asio::ip::tcp::socket socket_;
  boost::asio::steady_timer deadline_timer_;
  bool timed_out_ = false;
  std::uint64_t armed_ = 0;  // which arm() the timer belongs to
  FrameDecoder decoder_{64 << 20};
  std::array<char, 65536> buffer_{};
  std::string token_;
};

}  // namespace avspeech::many_displays
