#include "client/net/async_link.hpp"

#include "client/net/tcp_connect.hpp"

#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

AsyncLink::AsyncLink(asio::io_context& io, Options options, Listener& listener)
    : io_(io),
      options_(std::move(options)),
      listener_(listener),
      protocol_(options_.protocol, *this),
      resolver_(io),
      clock_timer_(io),
      retry_timer_(io) {
  if (options_.retry) backoff_.emplace(*options_.retry);
}

void AsyncLink::start() {
  closed_ = false;
  connect();
}

void AsyncLink::close() {
  closed_ = true;
  ++generation_;
  connected_ = false;
  shut();
  resolver_.cancel();
  clock_timer_.cancel();
  retry_timer_.cancel();
}

std::uint64_t AsyncLink::request(v1::Request request) {
  const auto id = protocol_.request(std::move(request));
  flush();
  return id;
}

void AsyncLink::send(const v1::Envelope& message) {
  protocol_.send(message);
  flush();
}

void AsyncLink::hurry() {
  if (closed_ || !retry_waiting_) return;
  if (backoff_) backoff_->reset();
  retry_timer_.cancel();
  connect();
}

void AsyncLink::connect() {
  retry_waiting_ = false;
  const auto generation = ++generation_;
  listener_.on_connecting();
  HostPort address;
  try {
    address = parse_host_port(options_.server);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  shut();
  open(address, generation);
}

void AsyncLink::connect_tcp(tcp::socket& socket, const HostPort& address, std::uint64_t generation,
                            std::function<void()> connected) {
  async_connect_tcp(
      socket, resolver_, address, options_.server, [this, generation] { return current(generation); },
      [this, &socket, generation, connected = std::move(connected)](const std::string& failure) {
        if (!current(generation)) return;
        if (!failure.empty()) return fail(failure);
        boost::system::error_code unknown;
        local_port_ = socket.local_endpoint(unknown).port();
        connected();
      });
}

bool AsyncLink::opened(std::uint64_t generation) {
  connected_ = true;
  write_pending_ = false;
  armed_tick_ns_.reset();
  protocol_.connected(to_ns(local_now()));
  flush();
  if (!current(generation)) return false;
  schedule_tick();
  return true;
}

bool AsyncLink::handled(std::uint64_t generation) {
  if (!current(generation)) return false;  // a listener closed it
  flush();
  if (!current(generation)) return false;
  schedule_tick();
  return true;
}

void AsyncLink::flush() {
  if (!connected_ || write_pending_) return;
  write_pending_ = begin_write(generation_);
}

void AsyncLink::written(std::uint64_t generation, const boost::system::error_code& ec) {
  if (!current(generation)) return;
  write_pending_ = false;
  if (ec) return fail("write failed: " + ec.message());
  flush();  // the next write: after a clock warm-up, the real request, stamped now
  if (current(generation)) schedule_tick();
}

void AsyncLink::schedule_tick() {
  const auto next = protocol_.next_tick_ns();
  if (!next || next == armed_tick_ns_) return;
  armed_tick_ns_ = next;
  clock_timer_.expires_at(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(*next)));
  const auto generation = generation_;
  clock_timer_.async_wait([this, generation](boost::system::error_code ec) {
    if (ec || !current(generation)) return;  // re-armed, or another connection's
    armed_tick_ns_.reset();
    protocol_.tick(to_ns(local_now()));
    flush();
    if (current(generation)) schedule_tick();
  });
}

void AsyncLink::on_welcome(const v1::Welcome& welcome) {
  if (backoff_) backoff_->reset();
  listener_.on_welcome(welcome);
}

void AsyncLink::fail(const std::string& why) {
  ++generation_;  // every handler of this connection now ignores itself
  connected_ = false;
  write_pending_ = false;
  shut();
  clock_timer_.cancel();
  armed_tick_ns_.reset();
  std::optional<std::chrono::milliseconds> retry_in;
  if (backoff_ && !closed_) {
    retry_in = backoff_->next();
    retry_waiting_ = true;
    retry_timer_.expires_after(*retry_in);
    const auto generation = generation_;
    retry_timer_.async_wait([this, generation](boost::system::error_code ec) {
      if (!ec && current(generation) && !closed_) connect();
    });
  }
  listener_.on_disconnected(why, retry_in);
}

}  // namespace avspeech
