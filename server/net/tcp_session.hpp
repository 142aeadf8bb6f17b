#pragma once
// A Session on a TCP connection: frames on a byte stream (varint-delimited protobuf or JSON
// lines, chosen by the first byte), read with the kernel's receive stamps, so that a clock
// request's t2 is when its bytes reached the socket, not when this thread woke up to read
// them. A write sends the clock replies and the next slice of bulk data in one go; writes
// that start together may go out together (SendBatch).
#include <array>
#include <string>
#include <vector>

#include "server/net/send_batch.hpp"
#include "server/net/session.hpp"

namespace avspeech {

class TcpSession final : public Session {
 public:
  // `batch`: where writes that start together are sent together (null, or disabled: one
  // write per session as it starts).
  TcpSession(boost::asio::ip::tcp::socket socket, std::uint64_t id, ClientHandler& handler, Logger& log,
             SessionLimits limits, SendBatch* batch = nullptr);

  void start();

 private:
  // Session
  void read() override;
  void resume_reading() override;
  bool begin_write() override;
  void message_limit_changed() override { decoder_.set_max_message_bytes(message_limit()); }
  void shut() override;

  void on_readable();
  void process(std::int64_t received_ns);
  void write_rest();             // buffers_, by asio::async_write
  void on_batched(long result);  // what the batch's send took of buffers_

  boost::asio::ip::tcp::socket socket_;
  SendBatch* batch_;
  FrameDecoder decoder_;
  std::array<char, 16384> read_buffer_{};
  std::string clock_out_;               // the clock replies of the write in progress
  std::vector<SharedFrame> in_flight_;  // its bulk frames
  std::vector<boost::asio::const_buffer> buffers_;
  bool reading_ = false;
  bool in_batch_ = false;  // buffers_ wait in the batch: the descriptor stays open until it has sent
};

}  // namespace avspeech
