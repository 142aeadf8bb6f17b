#pragma once
// One browser (or any WebSocket client) speaking the avspeech protocol: one protocol message
// per WebSocket message, canonical JSON in text messages or protobuf in binary ones, the
// same Hello, roles, tokens, clock exchange and requests as on TCP. The same limits apply
// as to a TCP session (SessionLimits: hello deadline, message sizes, the bounded queue,
// answers that pause its requests), through the same OutgoingQueue and ConnectionDeadlines;
// a peer that sends nothing for the idle timeout is pinged, and dropped if it stays silent;
// a message begun must be finished within the frame deadline; a refused peer is not read
// on (its close frame is sent and the connection ends, as a TCP one does).
// Beast reads through a StampedSocket, so a clock request's t2 is the kernel's receive stamp
// of the bytes that completed its message, as on TCP, not when this thread got round to it.
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "common/framing.hpp"
#include "common/log.hpp"
#include "common/stamped_socket.hpp"
#include "server/net/client_link.hpp"
#include "server/net/connection_deadlines.hpp"
#include "server/net/deadline_timer.hpp"
#include "server/net/connection_registry.hpp"
#include "server/net/outgoing_queue.hpp"
#include "server/web/http_session.hpp"

namespace avspeech::web {

class WebSocketSession final : public ClientLink,
                               public ManagedConnection,
                               public std::enable_shared_from_this<WebSocketSession> {
 public:
  // `forwarded_for`: the client's address as a trusted proxy gave it (forwarded_client.hpp),
  // for the log and the limits per address, instead of the proxy's.
  WebSocketSession(boost::beast::tcp_stream stream, std::uint64_t id, ClientHandler& handler, Logger& log,
                   SessionLimits limits, std::chrono::seconds idle_timeout,
                   std::optional<std::string> forwarded_for = std::nullopt);

  // Completes the upgrade `request` asked for, then reads.
  void start(UpgradeRequest request);

  std::uint64_t link_id() const override { return id_; }
  std::string peer() const override { return peer_; }
  std::string address() const override { return address_; }
  bool is_loopback() const override { return loopback_; }
  void send(const v1::Envelope& message) override;
  void send(const EncodedMessage& message) override;
  void send_uncounted(const v1::Envelope& message) override;
  void admit() override;
  void close_after_flush() override;

  ClientLink& link() override { return *this; }
  bool admitted() const override { return admitted_; }
  void close() override;

 private:
  using Traffic = OutgoingQueue::Traffic;
  using Clock = ConnectionDeadlines::Clock;

  void read();
  void on_message(std::int64_t received_ns);  // received_ns: t2, should it be a clock request
  void queue(SharedFrame message, Traffic traffic);
  void write();
  void end_after_flush();  // everything written: the close, as befits the peer
  void drop(LogLevel level, const std::string& why);
  void arm_deadline();
  void on_deadline();

  boost::beast::websocket::stream<StampedSocket> ws_;
  std::uint64_t id_;
  ClientHandler& handler_;
  Logger& log_;
  SessionLimits limits_;
  std::string peer_, address_;
  bool loopback_ = false;
  WireFormat format_ = WireFormat::json;  // what the client last sent: answers go the same way
  boost::beast::flat_buffer buffer_;
  DeadlineTimer deadline_timer_;
  ConnectionDeadlines deadlines_;
  OutgoingQueue outgoing_;
  std::deque<SharedFrame> writing_;  // what the current write and the ones after it send
  bool accepted_ = false;
  bool reading_ = false;
  bool paused_ = false;
  bool admitted_ = false;
  bool write_in_progress_ = false;
  bool closing_ = false;
  bool closed_ = false;
};

}  // namespace avspeech::web
