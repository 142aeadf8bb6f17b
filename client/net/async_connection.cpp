#include "client/net/async_connection.hpp"

#include <cerrno>
#include <cstring>

#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {
constexpr std::size_t kReadBufferBytes = 64 * 1024;
}  // namespace

AsyncConnection::AsyncConnection(asio::io_context& io, Options options, Listener& listener)
    : AsyncLink(io, options, listener), socket_(io), read_buffer_(options.read_buffer) {
  if (read_buffer_.empty()) own_buffer_.resize(kReadBufferBytes);
}

AsyncConnection::~AsyncConnection() { close(); }

void AsyncConnection::shut() {
  boost::system::error_code ignored;
  socket_.close(ignored);
}

void AsyncConnection::open(const HostPort& address, std::uint64_t generation) {
  socket_ = tcp::socket(io());
  connect_tcp(socket_, address, generation, [this, generation] { on_connected(generation); });
}

void AsyncConnection::on_connected(std::uint64_t generation) {
  boost::system::error_code ignored;
  socket_.set_option(tcp::no_delay(true), ignored);
  enable_receive_timestamps(socket_.native_handle());
  socket_.non_blocking(true, ignored);  // reads go through receive_stamped, until EAGAIN
  if (opened(generation)) wait_readable();
}

void AsyncConnection::wait_readable() {
  const auto generation = this->generation();
  socket_.async_wait(tcp::socket::wait_read, [this, generation](boost::system::error_code ec) {
    if (!current(generation)) return;
    if (ec) return fail("connection lost: " + ec.message());
    on_readable(generation);
  });
}

void AsyncConnection::on_readable(std::uint64_t generation) {
  for (;;) {
    const std::span<char> into = buffer();
    set_last_receive(receive_stamped(socket_.native_handle(), into));
    const Received& got = last_receive();
    if (got.bytes < 0) {
      if (got.error == EAGAIN || got.error == EWOULDBLOCK) break;
      if (got.error == EINTR) continue;
      return fail(std::string("connection lost: ") + std::strerror(got.error));
    }
    if (got.bytes == 0) return fail("connection lost: the server closed the connection");
    if (!protocol().received(std::string_view(into.data(), static_cast<std::size_t>(got.bytes)), got.arrival_ns()))
      return fail(protocol().failure());
    if (!current(generation)) return;  // a listener closed it
  }
  if (handled(generation)) wait_readable();
}

bool AsyncConnection::begin_write(std::uint64_t generation) {
  writing_ = protocol().take_output(to_ns(local_now()));
  if (writing_.empty()) return false;
  asio::async_write(socket_, asio::buffer(writing_),
                    [this, generation](boost::system::error_code ec, std::size_t) { written(generation, ec); });
  return true;
}

}  // namespace avspeech
