#include "server/net/tcp_session.hpp"

#include <cerrno>
#include <cstring>

#include "common/socket_receive.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

TcpSession::TcpSession(tcp::socket socket, std::uint64_t id, ClientHandler& handler, Logger& log, SessionLimits limits,
                       SendBatch* batch)
    : Session(socket.get_executor(), id, handler, log, limits, peer_name(socket), Framing::stream,
              WireFormat::binary),
      socket_(std::move(socket)), batch_(batch && batch->enabled() ? batch : nullptr), decoder_(message_limit()) {
  boost::system::error_code ec;
  socket_.set_option(tcp::no_delay(true), ec);
  socket_.non_blocking(true, ec);
  bound_kernel_send_buffer(socket_.native_handle());
  enable_receive_timestamps(socket_.native_handle());
}

void TcpSession::start() {
  arm_deadline();
  opened();
}

void TcpSession::read() {
  if (reading_ || !may_read()) return;
  reading_ = true;
  socket_.async_wait(tcp::socket::wait_read, [this, self = shared_from_this()](boost::system::error_code ec) {
    reading_ = false;
    if (closed()) return;
    if (ec) {
      if (ec != asio::error::operation_aborted) log().peer(address(), LogLevel::debug, peer() + ": wait: " + ec.message());
      return close();
    }
    on_readable();
  });
}

void TcpSession::on_readable() {
  const Received r = receive_stamped(socket_.native_handle(), read_buffer_);
  if (r.bytes < 0 && (r.error == EAGAIN || r.error == EWOULDBLOCK || r.error == EINTR)) return read();
  if (r.bytes <= 0) {
    if (r.bytes < 0) log().peer(address(), LogLevel::debug, peer() + ": read: " + std::strerror(r.error));
    return close();
  }
  // t2 of any clock request in these bytes: when they reached the socket, not when this
  // thread woke up to read them.
  decoder_.feed(std::string_view(read_buffer_.data(), static_cast<std::size_t>(r.bytes)));
  process(r.arrival_ns());
  arm_deadline();
  read();
}

void TcpSession::resume_reading() {
  process(to_ns(server_now()));  // the requests already read first
  read();
}

void TcpSession::process(std::int64_t received_ns) {
  set_format(decoder_.format().value_or(WireFormat::binary));
  v1::Envelope message;
  bool progressed = false;
  while (may_read()) {
    const FrameDecoder::Result r = decoder_.next(message);
    if (r.kind == FrameDecoder::Result::Kind::need_more) break;
    progressed = true;
    received(r, message, received_ns);
    if (r.kind == FrameDecoder::Result::Kind::fatal || closed()) return;
  }
  if (progressed || decoder_.buffered() == 0) deadlines().frame_done();
  if (decoder_.buffered() > 0 && !paused()) deadlines().frame_begun(Clock::now());
}

bool TcpSession::begin_write() {
  clock_out_.clear();
  buffers_.clear();
  in_flight_ = take_frames();
  // Clock replies go first, stamped last: as close to the write as possible.
  take_clock_replies([this, wire = format()](const v1::Envelope& reply) { append_frame(reply, wire, clock_out_); });
  if (!clock_out_.empty()) buffers_.emplace_back(asio::buffer(clock_out_));
  for (const auto& f : in_flight_) buffers_.emplace_back(asio::buffer(*f));
  if (buffers_.empty()) return false;
  // Clock replies are stamped for this very moment: they never wait for the batch's turn.
  if (batch_ && clock_out_.empty()) {
    in_batch_ = true;
    batch_->add(socket_.native_handle(), buffers_, [this, self = shared_from_this()](long result) { on_batched(result); });
  } else {
    write_rest();
  }
  return true;
}

void TcpSession::write_rest() {
  asio::async_write(socket_, buffers_,
                    [this, self = shared_from_this()](boost::system::error_code ec, std::size_t) { written(ec); });
}

void TcpSession::on_batched(long result) {
  in_batch_ = false;
  if (closed()) {
    boost::system::error_code ignored;
    socket_.close(ignored);  // kept open for the batch: the number must not be reused under it
    return written({});
  }
  if (result < 0 && result != -EAGAIN && result != -EWOULDBLOCK && result != -EINTR && result != -ECANCELED)
    return written(boost::system::error_code(static_cast<int>(-result), boost::system::system_category()));
  // What the socket did not take goes the usual way.
  std::size_t sent = result > 0 ? static_cast<std::size_t>(result) : 0;
  std::size_t whole = 0;
  while (whole < buffers_.size() && sent >= buffers_[whole].size()) sent -= buffers_[whole++].size();
  buffers_.erase(buffers_.begin(), buffers_.begin() + static_cast<std::ptrdiff_t>(whole));
  if (buffers_.empty()) return written({});
  buffers_.front() += sent;
  write_rest();
}

void TcpSession::shut() {
  boost::system::error_code ignored;
  socket_.shutdown(tcp::socket::shutdown_both, ignored);
  if (!in_batch_) socket_.close(ignored);  // else once the batch has sent (on_batched)
}

}  // namespace avspeech
