#pragma once
// A Session on a WebSocket (a browser, or any WebSocket client speaking the avspeech
// protocol): one protocol message per WebSocket message, canonical JSON in text messages or
// protobuf in binary ones, answered in the form the client last sent; the same Hello,
// roles, tokens, clock exchange, requests and limits as on TCP, since the rules are the
// Session's. What is the WebSocket's own: a peer that sends nothing for the idle timeout is
// pinged, and dropped if it stays silent; a message is read as its data comes, so one begun
// and not finished meets the frame deadline; an admitted client's connection ends with the
// closing handshake, a refused peer's with a close frame and no more reading (as a TCP one
// does).
// Beast reads through a StampedSocket, so a clock request's t2 is the kernel's receive stamp
// of the bytes that completed its message, as on TCP, not when this thread got round to it.
#include <chrono>
#include <deque>
#include <optional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "common/stamped_socket.hpp"
#include "server/net/session.hpp"
#include "server/web/http_session.hpp"

namespace avspeech::web {

class WebSocketSession final : public Session {
 public:
  // `forwarded_for`: the client's address as a trusted proxy gave it (forwarded_client.hpp),
  // for the log and the limits per address, instead of the proxy's.
  WebSocketSession(boost::beast::tcp_stream stream, std::uint64_t id, ClientHandler& handler, Logger& log,
                   SessionLimits limits, std::chrono::seconds idle_timeout,
                   std::optional<std::string> forwarded_for = std::nullopt);

  // Completes the upgrade `request` asked for, then reads.
  void start(UpgradeRequest request);

 private:
  // Session
  void read() override;
  bool begin_write() override;
  void message_limit_changed() override { ws_.read_message_max(message_limit()); }
  void end() override;
  void shut() override;

  void on_message(std::int64_t received_ns);  // received_ns: t2, should it be a clock request

  boost::beast::websocket::stream<StampedSocket> ws_;
  boost::beast::flat_buffer buffer_;
  std::deque<SharedFrame> writing_;  // what the current write and the ones after it send
  bool reading_ = false;
};

}  // namespace avspeech::web
