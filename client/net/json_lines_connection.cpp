#include "client/net/json_lines_connection.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>

#include "client/net/tcp_connect.hpp"
#include "common/host_port.hpp"
#include "common/protocol_constants.hpp"
#include "common/socket_receive.hpp"
#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {
constexpr std::size_t kLineReadBufferBytes = 64 * 1024;
}  // namespace

JsonLinesConnection::JsonLinesConnection(asio::io_context& io, Options options, Host& host)
    : io_(io),
      options_(std::move(options)),
      host_(host),
      socket_(io),
      resolver_(io),
      wake_timer_(io),
      retry_timer_(io),
      read_buffer_(kLineReadBufferBytes),
      backoff_(options_.retry) {}

void JsonLinesConnection::start() {
  closed_ = false;
  connect();
}

void JsonLinesConnection::close() {
  closed_ = true;
  ++generation_;
  connected_ = false;
  boost::system::error_code ignored;
  socket_.close(ignored);
  resolver_.cancel();
  wake_timer_.cancel();
  retry_timer_.cancel();
}

void JsonLinesConnection::connect() {
  const auto generation = ++generation_;
  host_.on_connecting();
  HostPort address;
  try {
    address = parse_host_port(options_.server);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  boost::system::error_code ignored;
  socket_.close(ignored);
  socket_ = tcp::socket(io_);
  partial_.clear();
  async_connect_tcp(
      socket_, resolver_, address, options_.server, [this, generation] { return current(generation); },
      [this, generation](const std::string& failure) {
        if (!current(generation)) return;
        if (!failure.empty()) return fail(failure);
        on_connected(generation);
      });
}

void JsonLinesConnection::on_connected(std::uint64_t generation) {
  boost::system::error_code ignored;
  socket_.set_option(tcp::no_delay(true), ignored);
  enable_receive_timestamps(socket_.native_handle());
  socket_.non_blocking(true, ignored);  // reads go through receive_stamped, until EAGAIN
  connected_ = true;
  write_pending_ = false;
  armed_wake_ns_.reset();
  host_.on_open(to_ns(local_now()));
  if (!current(generation)) return;
  flush();
  if (!current(generation)) return;
  arm_wake();
  wait_readable();
}

void JsonLinesConnection::wait_readable() {
  const auto generation = generation_;
  socket_.async_wait(tcp::socket::wait_read, [this, generation](boost::system::error_code ec) {
    if (!current(generation)) return;
    if (ec) return fail("connection lost: " + ec.message());
    on_readable(generation);
  });
}

void JsonLinesConnection::on_readable(std::uint64_t generation) {
  for (;;) {
    const Received got = receive_stamped(socket_.native_handle(), read_buffer_);
    if (got.bytes < 0) {
      if (got.error == EAGAIN || got.error == EWOULDBLOCK) break;
      if (got.error == EINTR) continue;
      return fail(std::string("connection lost: ") + std::strerror(got.error));
    }
    if (got.bytes == 0) return fail("connection lost: the server closed the connection");
    // Every message ended in this read arrived by its stamp (a message's last bytes are its arrival).
    std::string_view bytes(read_buffer_.data(), static_cast<std::size_t>(got.bytes));
    for (std::size_t end; (end = bytes.find('\n')) != std::string_view::npos; bytes.remove_prefix(end + 1)) {
      std::string_view line = bytes.substr(0, end);
      if (!partial_.empty()) {
        partial_.append(line);
        line = partial_;
      }
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      const bool ok = line.empty() || host_.on_message(line, got.arrival_ns());
      partial_.clear();
      if (!current(generation)) return;  // the host closed it
      if (!ok) return fail("the protocol failed");
    }
    partial_.append(bytes);
    if (partial_.size() > protocol::kMaxServerMessageBytes) return fail("bad data from the server: a line over the size limit");
  }
  flush();
  if (!current(generation)) return;
  arm_wake();
  wait_readable();
}

void JsonLinesConnection::flush() {
  if (!connected_ || write_pending_) return;
  auto next = host_.take_message(to_ns(local_now()));
  if (!next) return;
  writing_ = std::move(*next);
  writing_ += '\n';
  write_pending_ = true;
  const auto generation = generation_;
  asio::async_write(socket_, asio::buffer(writing_),
                    [this, generation](boost::system::error_code ec, std::size_t) { written(generation, ec); });
}

void JsonLinesConnection::written(std::uint64_t generation, const boost::system::error_code& ec) {
  if (!current(generation)) return;
  write_pending_ = false;
  if (ec) return fail("write failed: " + ec.message());
  flush();  // the next write: after a clock warm-up, the real request, stamped now
  if (current(generation)) arm_wake();
}

void JsonLinesConnection::arm_wake() {
  if (!connected_ || write_pending_) return;  // written() comes back here
  const std::int64_t next = host_.next_wake_ns();
  if (next == std::numeric_limits<std::int64_t>::max() || next == armed_wake_ns_) return;
  if (next <= to_ns(local_now())) return flush();  // due already: written() re-arms
  armed_wake_ns_ = next;
  wake_timer_.expires_at(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(next)));
  const auto generation = generation_;
  wake_timer_.async_wait([this, generation](boost::system::error_code ec) {
    if (ec || !current(generation)) return;  // re-armed, or another connection's
    armed_wake_ns_.reset();
    flush();
    if (current(generation)) arm_wake();
  });
}

void JsonLinesConnection::fail(const std::string& why) {
  ++generation_;  // every handler of this connection now ignores itself
  connected_ = false;
  write_pending_ = false;
  boost::system::error_code ignored;
  socket_.close(ignored);
  wake_timer_.cancel();
  armed_wake_ns_.reset();
  std::optional<std::chrono::milliseconds> retry_in;
  if (!closed_) {
    retry_in = backoff_.next();
    retry_timer_.expires_after(*retry_in);
    const auto generation = generation_;
    retry_timer_.async_wait([this, generation](boost::system::error_code ec) {
      if (!ec && current(generation) && !closed_) connect();
    });
  }
  host_.on_disconnected(why, retry_in);
}

}  // namespace avspeech
