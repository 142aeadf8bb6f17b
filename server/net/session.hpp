#pragma once
// One client connection: framing, a bounded send queue, deadlines, and the clock exchange,
// which is answered here, ahead of any queued bulk data, with its receive time the kernel's
// stamp of the request's arrival and its send time stamped just before the write.
//
// What a peer can make the server hold is bounded: before its hello, frames of a few KiB
// and a deadline to say hello; then frames up to the message limit, each to be finished
// within a deadline once begun; answers not yet read pause the reading of its requests
// (so asking and never reading costs it, not the server); and everything unsent is bounded
// by the queue limit, past which it is dropped. A session never calls back into its handler
// from a call the handler made: closes are posted.
#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/framing.hpp"
#include "common/log.hpp"
#include "server/net/client_link.hpp"
#include "server/net/connection_deadlines.hpp"
#include "server/net/deadline_timer.hpp"
#include "server/net/connection_registry.hpp"
#include "server/net/outgoing_queue.hpp"
#include "server/net/send_batch.hpp"

namespace avspeech {

class Session final : public ClientLink, public ManagedConnection, public std::enable_shared_from_this<Session> {
 public:
  // `batch`: where writes that start together are sent together (null, or disabled: one
  // write per session as it starts).
  Session(boost::asio::ip::tcp::socket socket, std::uint64_t id, ClientHandler& handler, Logger& log,
          SessionLimits limits, SendBatch* batch = nullptr);

  void start();

  std::uint64_t link_id() const override { return id_; }
  std::string peer() const override { return peer_; }
  std::string address() const override { return address_; }
  bool is_loopback() const override { return loopback_; }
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

 private:
  using Traffic = OutgoingQueue::Traffic;

  WireFormat format() const { return decoder_.format().value_or(WireFormat::binary); }
  void read();
  void on_readable();
  void process(std::int64_t received_ns);
  void queue(SharedFrame frame, Traffic traffic);
  void write();
  void write_rest();                       // buffers_, by asio::async_write
  void on_batched(long result);            // what the batch's send took of buffers_
  void on_written(const boost::system::error_code& ec);
  void drop(LogLevel level, const std::string& why);
  void arm_deadline();
  void on_deadline();

  boost::asio::ip::tcp::socket socket_;
  std::uint64_t id_;
  ClientHandler& handler_;
  Logger& log_;
  SessionLimits limits_;
  SendBatch* batch_;
  std::string peer_, address_;
  bool loopback_ = false;
  FrameDecoder decoder_;
  std::array<char, 16384> read_buffer_{};
  DeadlineTimer deadline_timer_;

  using Clock = ConnectionDeadlines::Clock;
  ConnectionDeadlines deadlines_;
  OutgoingQueue outgoing_;
  std::string clock_out_;                 // the clock replies of the write in progress
  std::vector<SharedFrame> in_flight_;    // its bulk frames
  std::vector<boost::asio::const_buffer> buffers_;
  bool reading_ = false;
  bool paused_ = false;   // reading waits until the peer has read its answers
  bool admitted_ = false;
  bool write_in_progress_ = false;
  bool in_batch_ = false;  // buffers_ wait in the batch: the descriptor stays open until it has sent
  bool closing_ = false;
  bool closed_ = false;
};

}  // namespace avspeech
