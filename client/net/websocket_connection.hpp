#pragma once
// A WebSocket connection to avspeechd's web listener (--web-listen, path /ws; docs/protocol.md
// section 2.5) on a given io_context, beside the client core (AsyncLink: hello, clock,
// writes, reconnection): Boost.Beast's client over a StampedSocket, one protocol message per
// WebSocket message (binary protobuf, or JSON text with WireFormat::json), each read stamped
// by the kernel as a TCP connection's are. A client that is not a browser: it sends no
// Origin, so only the token rules apply to it.
//
// Its handlers refer to it: destroy it only once its io_context runs no more of them
// (stopped, or run out of work after close()).
#include <optional>
#include <string>
#include <vector>

#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/websocket.hpp>

#include "client/net/async_link.hpp"
#include "common/stamped_socket.hpp"

namespace avspeech {

class WebSocketConnection final : public AsyncLink {
 public:
  // `options.server` is the web listener's HOST:PORT; the framing is set to messages.
  WebSocketConnection(boost::asio::io_context& io, Options options, Listener& listener);
  ~WebSocketConnection() override;

 private:
  // AsyncLink
  void open(const HostPort& address, std::uint64_t generation) override;
  bool begin_write(std::uint64_t generation) override;
  void shut() override;

  void read(std::uint64_t generation);
  void write_next(std::uint64_t generation);

  // Made anew for every connection (a Beast stream is not reused after an error).
  std::optional<boost::beast::websocket::stream<StampedSocket>> ws_;
  boost::beast::flat_buffer read_buffer_;
  std::vector<std::string> writing_;  // the messages of the write in progress
  std::size_t next_ = 0;              // the one being written
};

}  // namespace avspeech
