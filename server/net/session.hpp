#pragma once
// One client connection's rules, whatever carries its bytes (TcpSession on TCP,
// web::WebSocketSession on WebSocket): the ClientLink the service talks to, a bounded send
// queue, the deadlines, admission, and the clock exchange, which is answered here, ahead of
// any queued bulk data, with its receive time the kernel's stamp of the request's arrival
// and its send time stamped just before the write.
//
// What a peer can make the server hold is bounded: before its hello, messages of a few KiB
// and a deadline to say hello; then messages up to the message limit, each to be finished
// within a deadline once begun; answers not yet read pause the reading of its requests (so
// asking and never reading costs it, not the server); and everything unsent is bounded by
// the queue limit, past which it is dropped. A session never calls back into its handler
// from a call the handler made: closes are posted.
//
// A transport adds how to read, write and end the connection: it hands each message it has
// read to received(), writes what begin_write() finds queued and calls written(), and is
// told when the message limit changes and when the connection is to end. Everything runs
// on the one network thread; nothing blocks.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/framing.hpp"
#include "common/log.hpp"
#include "common/time.hpp"
#include "server/net/client_link.hpp"
#include "server/net/connection_deadlines.hpp"
#include "server/net/connection_registry.hpp"
#include "server/net/deadline_timer.hpp"
#include "server/net/outgoing_queue.hpp"

namespace avspeech {

// Who is at the other end, for the log and the limits per address.
struct PeerName {
  std::string address;  // the address alone
  std::string name;     // as the log names the connection ("address:port")
  bool loopback = false;
};
// The remote end of `socket`; empty if it has none (no longer connected).
PeerName peer_name(const boost::asio::ip::tcp::socket& socket);

class Session : public ClientLink, public ManagedConnection, public std::enable_shared_from_this<Session> {
 public:
  // How the transport delimits messages: a byte stream of frames (TCP), or whole messages
  // (WebSocket), which carry no framing of their own.
  enum class Framing { stream, messages };

  ~Session() override = default;
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // ClientLink
  std::uint64_t link_id() const override { return id_; }
  std::string peer() const override { return peer_.name; }
  std::string address() const override { return peer_.address; }
  bool is_loopback() const override { return peer_.loopback; }
  void send(const v1::Envelope& message) override;
  void send(const EncodedMessage& message) override;
  void send_uncounted(const v1::Envelope& message) override;
  void admit() override;
  void close_after_flush() override;  // ClientLink and ManagedConnection

  // ManagedConnection
  ClientLink& link() override { return *this; }
  bool admitted() const override { return admitted_; }
  // Closes now; the handler hears of it by post, never from inside this call.
  void close() override;

 protected:
  using Clock = ConnectionDeadlines::Clock;
  using Traffic = OutgoingQueue::Traffic;

  // `format`: the wire format until the peer's own is known (set_format).
  Session(const boost::asio::any_io_executor& executor, std::uint64_t id, ClientHandler& handler, Logger& log,
          SessionLimits limits, PeerName peer, Framing framing, WireFormat format);

  // The transport's part.
  // Waits for the peer's next bytes, unless reading may not go on (may_read()).
  virtual void read() = 0;
  // Reading was paused for unread answers and may go on: what was read meanwhile first.
  virtual void resume_reading() { read(); }
  // Starts writing what is queued (take_clock_replies() first, then take_frames()) and calls
  // written() once it is done; false when nothing was queued.
  virtual bool begin_write() = 0;
  // message_limit() changed (the peer was admitted).
  virtual void message_limit_changed() = 0;
  // Everything is written and the connection is closing: end it, as befits the peer.
  virtual void end() { close(); }
  // Closes the socket at once (close() does the rest).
  virtual void shut() = 0;

  // For the transport.
  // The connection is up (a handshake done, if any): the session reads and writes from now.
  void opened();
  // One message the transport has read, or why it could not be, with the kernel's stamp of
  // the bytes that completed it (t2, should it be a clock request).
  void received(const FrameDecoder::Result& result, const v1::Envelope& message, std::int64_t received_ns);
  void written(const boost::system::error_code& ec);
  // Whether reading may go on: not while closing, nor while answers wait unread (then it
  // pauses, until the peer has read enough).
  bool may_read();
  void set_format(WireFormat format);
  // Hands each clock reply due to `each`, stamped the moment before: as close to its write
  // as can be.
  template <class Each>
  void take_clock_replies(Each&& each);
  // The next slice of bulk data: small enough that a clock reply never waits long behind it,
  // sent from the queued frames themselves (shared with other clients, not copied).
  std::vector<SharedFrame> take_frames() { return outgoing_.take_frames(kWriteSlice); }
  // The transport's own last write (a close frame): no other write may start meanwhile.
  void hold_writes() { write_in_progress_ = true; }
  void arm_deadline();
  // Fixes the socket's kernel send buffer at the limit's size: a client that stops reading
  // then shows in the queue (and is dropped) after a bounded amount, not after megabytes.
  void bound_kernel_send_buffer(int native_socket) const;
  // Incoming messages' limit: a few KiB before the hello is accepted, the message limit after.
  std::size_t message_limit() const;

  WireFormat format() const { return format_; }
  Logger& log() { return log_; }
  ConnectionDeadlines& deadlines() { return deadlines_; }
  bool paused() const { return paused_; }
  bool closing() const { return closing_; }
  bool closed() const { return closed_; }

 private:
  static constexpr std::size_t kWriteSlice = 64 * 1024;

  SharedFrame encode(const v1::Envelope& message) const;
  void queue(SharedFrame frame, Traffic traffic);
  void drop(LogLevel level, const std::string& why);
  void write();
  void on_deadline();

  boost::asio::any_io_executor executor_;
  std::uint64_t id_;
  ClientHandler& handler_;
  Logger& log_;
  SessionLimits limits_;
  PeerName peer_;
  Framing framing_;
  WireFormat format_;  // what the peer speaks: answers go the same way
  DeadlineTimer deadline_timer_;
  ConnectionDeadlines deadlines_;
  OutgoingQueue outgoing_;
  bool open_ = false;
  bool paused_ = false;  // reading waits until the peer has read its answers
  bool admitted_ = false;
  bool write_in_progress_ = false;
  bool closing_ = false;
  bool closed_ = false;
};

template <class Each>
void Session::take_clock_replies(Each&& each) {
  v1::Envelope e;
  auto* reply = e.mutable_clock_reply();
  for (const auto& pending : outgoing_.take_clock_replies()) {
    reply->set_client_send_ns(pending.t1);
    reply->set_server_receive_ns(pending.t2);
    reply->set_server_send_ns(to_ns(server_now()));
    each(std::as_const(e));
  }
}

}  // namespace avspeech
