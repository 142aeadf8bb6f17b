#include "bench/many_displays/light_display.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

#include <sys/socket.h>

#include "common/socket_receive.hpp"

namespace avspeech::many_displays {

namespace asio = boost::asio;
using asio::ip::tcp;

LightDisplay::LightDisplay(asio::io_context& io, tcp::endpoint server, std::string name, std::span<char> read_buffer)
    : socket_(io), server_(server), name_(std::move(name)), read_buffer_(read_buffer), clock_timer_(io) {}

void LightDisplay::start() {
  socket_.async_connect(server_, [this](boost::system::error_code ec) {
    if (closed_) return;
    if (ec) return fail("cannot connect: " + ec.message());
    on_connected();
  });
}

void LightDisplay::close() {
  closed_ = true;
  clock_timer_.cancel();
  boost::system::error_code ignored;
  socket_.close(ignored);
}

const TimelineArrival* LightDisplay::arrival(UtteranceId utterance) const {
  const auto it = std::find_if(arrivals_.begin(), arrivals_.end(),
                               [&](const TimelineArrival& a) { return a.utterance == utterance; });
  return it == arrivals_.end() ? nullptr : &*it;
}

std::optional<ClockReading> LightDisplay::clock_at(std::int64_t local_ns) const {
  const SpeechView v = state_.view(local_ns);
  if (!v.clock_ready) return std::nullopt;
  return ClockReading{v.server_ns - local_ns, v.error_bound_ns};
}

void LightDisplay::on_connected() {
  boost::system::error_code ec;
  socket_.set_option(tcp::no_delay(true), ec);
  // The kernel stamps each received segment: the arrival time of a chunk, independent of
  // how long this one thread took to get round to this display.
  enable_receive_timestamps(socket_.native_handle());
  socket_.non_blocking(true, ec);
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(1);
  hello.mutable_hello()->set_role(v1::ROLE_DISPLAY);
  hello.mutable_hello()->set_client_name(name_);
  write(encode_frame(hello, WireFormat::binary));
  send_clock_request();
  wait_readable();
}

void LightDisplay::send_clock_request() {
  v1::Envelope request;
  request.mutable_clock_request()->set_client_send_ns(to_ns(server_now()));  // t1, as late as possible
  write(encode_frame(request, WireFormat::binary));
  clock_timer_.expires_after(state_.next_clock_interval());
  clock_timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec && !closed_) send_clock_request();
  });
}

void LightDisplay::wait_readable() {
  socket_.async_wait(tcp::socket::wait_read, [this](boost::system::error_code ec) {
    if (closed_) return;
    if (ec) return fail("connection lost: " + ec.message());
    on_readable();
  });
}

void LightDisplay::on_readable() {
  for (;;) {
    const Received got = receive_stamped(socket_.native_handle(), read_buffer_);
    const std::int64_t read_ns = got.read_ns;  // t4: before anything else is done
    const long n = got.bytes;
    if (n < 0) {
      if (got.error == EAGAIN || got.error == EWOULDBLOCK) break;
      if (got.error == EINTR) continue;
      return fail(std::string("connection lost: ") + std::strerror(got.error));
    }
    if (n == 0) return fail("the server closed the connection");
    const std::int64_t kernel_ns = got.arrival_ns();
    decoder_.feed(std::string_view(read_buffer_.data(), static_cast<std::size_t>(n)));
    v1::Envelope message;
    for (;;) {
      const auto r = decoder_.next(message);
      if (r.kind == FrameDecoder::Result::Kind::need_more) break;
      if (r.kind != FrameDecoder::Result::Kind::message) return fail("bad data from the server: " + r.error);
      handle(message, read_ns, kernel_ns);
      if (closed_) return;
    }
  }
  wait_readable();
}

void LightDisplay::handle(const v1::Envelope& message, std::int64_t read_ns, std::int64_t kernel_ns) {
  if (message.has_clock_reply()) {
    const auto& c = message.clock_reply();
    state_.add_clock_sample({c.client_send_ns(), c.server_receive_ns(), c.server_send_ns(), read_ns});
    ++clock_samples_;
  } else if (message.has_welcome()) {
    welcomed_ = true;
    state_.on_connected(message.welcome());
  } else if (message.has_error()) {
    fail("the server sent an error: " + message.error().message());
  } else {
    if (message.has_timeline()) on_timeline(message.timeline(), read_ns, kernel_ns);
    state_.on_message(message);
  }
}

void LightDisplay::on_timeline(const v1::TimelineChunk& chunk, std::int64_t read_ns, std::int64_t kernel_ns) {
  auto it = std::find_if(arrivals_.begin(), arrivals_.end(),
                         [&](const TimelineArrival& a) { return a.utterance == chunk.utterance(); });
  if (it == arrivals_.end()) {
    arrivals_.push_back({chunk.utterance(), kernel_ns, read_ns});
    it = std::prev(arrivals_.end());
  }
  if (chunk.begin() != it->next_begin) it->gap = true;
  it->next_begin = chunk.end();
  if (chunk.final() && !it->gap) it->complete = true;
}

void LightDisplay::write(std::string frame) {
  outgoing_.push_back(std::move(frame));
  if (outgoing_.size() > 1) return;  // a write is in progress
  const auto next = [this](auto&& self) -> void {
    asio::async_write(socket_, asio::buffer(outgoing_.front()), [this, self](boost::system::error_code ec, std::size_t) {
      if (closed_) return;
      if (ec) return fail("write failed: " + ec.message());
      outgoing_.pop_front();
      if (!outgoing_.empty()) self(self);
    });
  };
  next(next);
}

void LightDisplay::fail(const std::string& why) {
  if (failure_.empty()) failure_ = why;
  close();
}

}  // namespace avspeech::many_displays
