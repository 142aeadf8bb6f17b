#pragma once
// One client connection: framing, a bounded send queue, and the clock exchange, which is
// answered here, ahead of any queued bulk data, with its receive time stamped as soon as
// the bytes are read and its send time stamped just before the write.
#include <deque>
#include <memory>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/framing.hpp"
#include "common/log.hpp"
#include "server/net/client_link.hpp"

namespace avspeech {

struct SessionLimits {
  std::size_t max_message_bytes = 2 << 20;   // incoming
  std::size_t max_queued_bytes = 8 << 20;    // outgoing, before the client is dropped
};

class Session final : public ClientLink, public std::enable_shared_from_this<Session> {
 public:
  Session(boost::asio::ip::tcp::socket socket, std::uint64_t id, ClientHandler& handler, Logger& log,
          SessionLimits limits);

  void start();
  // Sends `message` and closes: for connections refused at accept time.
  void reject(const v1::Envelope& message);

  std::uint64_t link_id() const override { return id_; }
  std::string peer() const override { return peer_; }
  bool is_loopback() const override { return loopback_; }
  void send(const v1::Envelope& message) override;
  void send(const EncodedMessage& message) override;
  void close_after_flush() override;
  void close();

 private:
  void read();
  void on_read(std::size_t bytes, std::int64_t received_ns);
  void write();
  void queue_frame(std::string frame);
  void send_error(v1::ErrorCode code, const std::string& message);

  boost::asio::ip::tcp::socket socket_;
  std::uint64_t id_;
  ClientHandler& handler_;
  Logger& log_;
  SessionLimits limits_;
  std::string peer_;
  bool loopback_ = false;
  FrameDecoder decoder_;
  std::array<char, 16384> read_buffer_{};

  struct PendingClockReply { std::int64_t t1, t2; };
  std::deque<PendingClockReply> clock_replies_;
  std::deque<std::string> bulk_;
  std::size_t bulk_bytes_ = 0;
  std::string writing_;
  bool write_in_progress_ = false;
  bool closing_ = false;
  bool closed_ = false;
};

}  // namespace avspeech
