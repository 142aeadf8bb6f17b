#include "bench/many_displays/control_link.hpp"

#include <stdexcept>

#include <boost/asio/redirect_error.hpp>
#include <boost/asio/use_awaitable.hpp>

namespace avspeech::many_displays {

namespace asio = boost::asio;
using asio::ip::tcp;

ControlLink::ControlLink(asio::io_context& io, std::string token)
    : socket_(io), deadline_timer_(io), token_(std::move(token)) {}

void ControlLink::arm(Deadline deadline) {
  timed_out_ = false;
  const std::uint64_t armed = ++armed_;
  deadline_timer_.expires_at(deadline);
  deadline_timer_.async_wait([this, armed](boost::system::error_code ec) {
    if (ec || armed != armed_) return;  // cancelled, or a deadline that already passed
    timed_out_ = true;
    boost::system::error_code ignored;
    socket_.cancel(ignored);
  });
}

asio::awaitable<void> ControlLink::connect(tcp::endpoint server, Deadline deadline) {
  arm(deadline);
  boost::system::error_code ec;
  co_await socket_.async_connect(server, asio::redirect_error(asio::use_awaitable, ec));
  ++armed_;
  deadline_timer_.cancel();
  if (ec) throw std::runtime_error("control connection: cannot connect: " + (timed_out_ ? "timed out" : ec.message()));
  socket_.set_option(tcp::no_delay(true), ec);
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(1);
  hello.mutable_hello()->set_role(v1::ROLE_CONTROL);
  hello.mutable_hello()->set_client_name("avspeech_many_displays control");
  hello.mutable_hello()->set_token(token_);
  co_await send(hello);
  for (;;) {
    const v1::Envelope reply = co_await receive(deadline);
    if (reply.has_welcome()) co_return;
    if (reply.has_error()) throw std::runtime_error("control connection refused: " + reply.error().message());
  }
}

asio::awaitable<void> ControlLink::send(const v1::Envelope& message) {
  const std::string frame = encode_frame(message, WireFormat::binary);
  boost::system::error_code ec;
  co_await asio::async_write(socket_, asio::buffer(frame), asio::redirect_error(asio::use_awaitable, ec));
  if (ec) throw std::runtime_error("control connection: write failed: " + ec.message());
}

asio::awaitable<v1::Envelope> ControlLink::receive(Deadline deadline) {
  v1::Envelope message;
  for (;;) {
    const auto r = decoder_.next(message);
    if (r.kind == FrameDecoder::Result::Kind::message) co_return message;
    if (r.kind != FrameDecoder::Result::Kind::need_more)
      throw std::runtime_error("control connection: bad data from the server: " + r.error);
    arm(deadline);
    boost::system::error_code ec;
    const std::size_t n =
        co_await socket_.async_read_some(asio::buffer(buffer_), asio::redirect_error(asio::use_awaitable, ec));
    ++armed_;  // a deadline firing after this read is not about the next one
    deadline_timer_.cancel();
    if (timed_out_) throw std::runtime_error("control connection: timed out waiting for the server");
    if (ec) throw std::runtime_error("control connection lost: " + ec.message());
    decoder_.feed(std::string_view(buffer_.data(), n));
  }
}

void ControlLink::close() {
  deadline_timer_.cancel();
  boost::system::error_code ignored;
  socket_.close(ignored);
}

}  // namespace avspeech::many_displays
