#include "client/net/async_connection.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/host_port.hpp"
#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {
constexpr std::size_t kReadBufferBytes = 64 * 1024;
}  // namespace

AsyncConnection::AsyncConnection(asio::io_context& io, Options options, Listener& listener)
    : io_(io),
      options_(std::move(options)),
      listener_(listener),
      protocol_(options_.protocol, *this),
      resolver_(io),
      socket_(io),
      clock_timer_(io),
      retry_timer_(io),
      jitter_(std::random_device{}()) {
  if (options_.read_buffer.empty()) own_buffer_.resize(kReadBufferBytes);
  if (options_.retry) backoff_ = options_.retry->first;
}

AsyncConnection::~AsyncConnection() { close(); }

void AsyncConnection::start() {
  closed_ = false;
  connect();
}

void AsyncConnection::close() {
  closed_ = true;
  ++generation_;
  connected_ = false;
  boost::system::error_code ignored;
  socket_.close(ignored);
  resolver_.cancel();
  clock_timer_.cancel();
  retry_timer_.cancel();
}

std::uint64_t AsyncConnection::request(v1::Request request) {
  const auto id = protocol_.request(std::move(request));
  flush();
  return id;
}

void AsyncConnection::send(const v1::Envelope& message) {
  protocol_.send(message);
  flush();
}

void AsyncConnection::connect() {
  const auto generation = ++generation_;
  listener_.on_connecting();
  HostPort address;
  try {
    address = parse_host_port(options_.server);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  boost::system::error_code ignored;
  socket_.close(ignored);
  socket_ = tcp::socket(io_);
  const auto connected = [this, generation](boost::system::error_code ec) {
    if (generation != generation_) return;
    if (ec) return fail("cannot connect to " + options_.server + ": " + ec.message());
    on_connected(generation);
  };
  // A numeric address needs no resolver (whose work runs on a thread of its own).
  boost::system::error_code not_numeric;
  const auto ip = asio::ip::make_address(address.host, not_numeric);
  if (!not_numeric) return socket_.async_connect(tcp::endpoint(ip, address.port), connected);
  resolver_.async_resolve(address.host, std::to_string(address.port),
                          [this, generation, connected](boost::system::error_code ec, tcp::resolver::results_type found) {
                            if (generation != generation_) return;
                            if (ec) return fail("cannot resolve " + options_.server + ": " + ec.message());
                            asio::async_connect(socket_, found,
                                                [connected](boost::system::error_code e, const tcp::endpoint&) { connected(e); });
                          });
}

void AsyncConnection::on_connected(std::uint64_t generation) {
  boost::system::error_code ignored;
  socket_.set_option(tcp::no_delay(true), ignored);
  enable_receive_timestamps(socket_.native_handle());
  socket_.non_blocking(true, ignored);  // reads go through receive_stamped, until EAGAIN
  connected_ = true;
  write_pending_ = false;
  armed_tick_ns_.reset();
  protocol_.connected(to_ns(local_now()));
  flush();
  if (generation != generation_) return;
  schedule_tick();
  wait_readable();
}

void AsyncConnection::wait_readable() {
  const auto generation = generation_;
  socket_.async_wait(tcp::socket::wait_read, [this, generation](boost::system::error_code ec) {
    if (generation != generation_) return;
    if (ec) return fail("connection lost: " + ec.message());
    on_readable(generation);
  });
}

void AsyncConnection::on_readable(std::uint64_t generation) {
  for (;;) {
    const std::span<char> into = buffer();
    last_receive_ = receive_stamped(socket_.native_handle(), into);
    const Received& got = last_receive_;
    if (got.bytes < 0) {
      if (got.error == EAGAIN || got.error == EWOULDBLOCK) break;
      if (got.error == EINTR) continue;
      return fail(std::string("connection lost: ") + std::strerror(got.error));
    }
    if (got.bytes == 0) return fail("connection lost: the server closed the connection");
    if (!protocol_.received(std::string_view(into.data(), static_cast<std::size_t>(got.bytes)), got.arrival_ns()))
      return fail(protocol_.failure());
    if (generation != generation_) return;  // a listener closed it
  }
  flush();
  if (generation != generation_) return;
  schedule_tick();
  wait_readable();
}

void AsyncConnection::flush() {
  if (!connected_ || write_pending_) return;
  writing_ = protocol_.take_output(to_ns(local_now()));
  if (writing_.empty()) return;
  write_pending_ = true;
  const auto generation = generation_;
  asio::async_write(socket_, asio::buffer(writing_), [this, generation](boost::system::error_code ec, std::size_t) {
    if (generation != generation_) return;
    write_pending_ = false;
    if (ec) return fail("write failed: " + ec.message());
    flush();  // the next write: after a clock warm-up, the real request, stamped now
    if (generation == generation_) schedule_tick();
  });
}

void AsyncConnection::schedule_tick() {
  const auto next = protocol_.next_tick_ns();
  if (!next || next == armed_tick_ns_) return;
  armed_tick_ns_ = next;
  clock_timer_.expires_at(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(*next)));
  const auto generation = generation_;
  clock_timer_.async_wait([this, generation](boost::system::error_code ec) {
    if (ec || generation != generation_) return;  // re-armed, or another connection's
    armed_tick_ns_.reset();
    protocol_.tick(to_ns(local_now()));
    flush();
    if (generation == generation_) schedule_tick();
  });
}

void AsyncConnection::on_welcome(const v1::Welcome& welcome) {
  if (options_.retry) backoff_ = options_.retry->first;
  listener_.on_welcome(welcome);
}

void AsyncConnection::fail(const std::string& why) {
  ++generation_;  // every handler of this connection now ignores itself
  connected_ = false;
  write_pending_ = false;
  boost::system::error_code ignored;
  socket_.close(ignored);
  clock_timer_.cancel();
  armed_tick_ns_.reset();
  std::optional<std::chrono::milliseconds> retry_in;
  if (options_.retry && !closed_) {
    std::uniform_real_distribution<double> spread(1 - options_.retry->jitter, 1 + options_.retry->jitter);
    retry_in = std::chrono::milliseconds(static_cast<long>(static_cast<double>(backoff_.count()) * spread(jitter_)));
    backoff_ = std::min(backoff_ * 2, options_.retry->max);
    retry_timer_.expires_after(*retry_in);
    const auto generation = generation_;
    retry_timer_.async_wait([this, generation](boost::system::error_code ec) {
      if (!ec && generation == generation_ && !closed_) connect();
    });
  }
  listener_.on_disconnected(why, retry_in);
}

}  // namespace avspeech
