#include "server/net/session.hpp"

#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

Session::Session(tcp::socket socket, std::uint64_t id, ClientHandler& handler, Logger& log, SessionLimits limits)
    : socket_(std::move(socket)), id_(id), handler_(handler), log_(log), limits_(limits),
      decoder_(limits.max_message_bytes) {
  boost::system::error_code ec;
  const auto remote = socket_.remote_endpoint(ec);
  if (!ec) {
    peer_ = remote.address().to_string() + ":" + std::to_string(remote.port());
    loopback_ = remote.address().is_loopback();
  }
  socket_.set_option(tcp::no_delay(true), ec);
}

void Session::start() { read(); }

void Session::reject(const v1::Envelope& message) {
  // The client's format is known only from its first byte: answer once it has spoken.
  closing_ = true;
  auto self = shared_from_this();
  socket_.async_read_some(asio::buffer(read_buffer_), [this, self, message](boost::system::error_code ec, std::size_t n) {
    if (!ec && n > 0) decoder_.feed(std::string_view(read_buffer_.data(), n));
    append_frame(message, decoder_.format().value_or(WireFormat::binary), writing_);
    write_in_progress_ = true;
    asio::async_write(socket_, asio::buffer(writing_), [this, self](boost::system::error_code, std::size_t) { close(); });
  });
}

void Session::read() {
  auto self = shared_from_this();
  socket_.async_read_some(asio::buffer(read_buffer_), [this, self](boost::system::error_code ec, std::size_t n) {
    const std::int64_t received_ns = to_ns(server_now());  // t2: before anything else is done
    if (ec) {
      if (ec != asio::error::eof && ec != asio::error::operation_aborted) log_.debug(peer_ + ": read: " + ec.message());
      close();
      return;
    }
    on_read(n, received_ns);
    if (!closed_ && !closing_) read();
  });
}

void Session::on_read(std::size_t bytes, std::int64_t received_ns) {
  decoder_.feed(std::string_view(read_buffer_.data(), bytes));
  v1::Envelope message;
  for (;;) {
    const FrameDecoder::Result r = decoder_.next(message);
    using Kind = FrameDecoder::Result::Kind;
    if (r.kind == Kind::need_more) return;
    if (r.kind == Kind::bad_message) {
      send_error(v1::ERROR_BAD_MESSAGE, r.error);
      continue;
    }
    if (r.kind == Kind::fatal) {
      log_.info(peer_ + ": " + r.error + "; closing");
      send_error(r.error.find("limit") != std::string::npos ? v1::ERROR_TOO_LARGE : v1::ERROR_BAD_MESSAGE, r.error);
      close_after_flush();
      return;
    }
    if (message.has_clock_request()) {
      clock_replies_.push_back({message.clock_request().client_send_ns(), received_ns});
      write();
      continue;
    }
    handler_.on_message(*this, message);
    if (closed_ || closing_) return;
  }
}

void Session::send(const v1::Envelope& message) {
  if (closed_ || closing_) return;
  queue_frame(encode_frame(message, decoder_.format().value_or(WireFormat::binary)));
}

void Session::send(const EncodedMessage& message) {
  if (closed_ || closing_) return;
  queue_frame(message.frame(decoder_.format().value_or(WireFormat::binary)));
}

void Session::queue_frame(std::string frame) {
  bulk_bytes_ += frame.size();
  bulk_.push_back(std::move(frame));
  if (bulk_bytes_ > limits_.max_queued_bytes) {
    log_.warn(peer_ + ": not reading (" + std::to_string(bulk_bytes_ / 1024) + " KiB queued); dropping the client");
    close();
    return;
  }
  write();
}

void Session::send_error(v1::ErrorCode code, const std::string& text) {
  v1::Envelope e;
  e.mutable_error()->set_code(code);
  e.mutable_error()->set_message(text);
  send(e);
}

void Session::close_after_flush() {
  if (closed_) return;
  closing_ = true;
  if (!write_in_progress_ && bulk_.empty() && clock_replies_.empty()) close();
}

void Session::write() {
  if (write_in_progress_ || closed_) return;
  writing_.clear();
  const WireFormat format = decoder_.format().value_or(WireFormat::binary);
  // Clock replies first, stamped now: as late as possible before they go out.
  while (!clock_replies_.empty()) {
    v1::Envelope e;
    auto* reply = e.mutable_clock_reply();
    reply->set_client_send_ns(clock_replies_.front().t1);
    reply->set_server_receive_ns(clock_replies_.front().t2);
    reply->set_server_send_ns(to_ns(server_now()));
    clock_replies_.pop_front();
    append_frame(e, format, writing_);
  }
  // Then bulk data in slices small enough that a clock reply never waits long behind it.
  constexpr std::size_t kSlice = 64 * 1024;
  while (!bulk_.empty() && writing_.size() < kSlice) {
    bulk_bytes_ -= bulk_.front().size();
    writing_ += bulk_.front();
    bulk_.pop_front();
  }
  if (writing_.empty()) {
    if (closing_) close();
    return;
  }
  write_in_progress_ = true;
  auto self = shared_from_this();
  asio::async_write(socket_, asio::buffer(writing_), [this, self](boost::system::error_code ec, std::size_t) {
    write_in_progress_ = false;
    if (ec) {
      close();
      return;
    }
    write();
  });
}

void Session::close() {
  if (closed_) return;
  closed_ = true;
  boost::system::error_code ignored;
  socket_.shutdown(tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
  bulk_.clear();
  clock_replies_.clear();
  handler_.on_disconnect(*this);
}

}  // namespace avspeech
