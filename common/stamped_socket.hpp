#pragma once
// A TCP socket as the lowest layer of a Boost.Beast stream, reading with the kernel's receive
// stamps (receive_stamped) and keeping the stamp of its last read, so that a WebSocket
// message's arrival is known as a TCP read's is: the client's t4 (WebSocketConnection, as
// AsyncConnection's) and the server's t2 (web::WebSocketSession, as Session's). Beast does
// the WebSocket protocol above it; this only reads and writes bytes. Header-only: its users
// link Boost::boost.
//
// Its handlers refer to it: destroy it only once its io_context runs no more of them.
#include <cerrno>
#include <cstddef>
#include <span>
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/websocket/teardown.hpp>

#include "common/socket_receive.hpp"

namespace avspeech {

class StampedSocket {
 public:
  using executor_type = boost::asio::ip::tcp::socket::executor_type;

  explicit StampedSocket(boost::asio::io_context& io) : socket_(io) {}
  // An accepted connection (the server's, once its HTTP upgrade request was read).
  explicit StampedSocket(boost::asio::ip::tcp::socket socket) : socket_(std::move(socket)) {}

  executor_type get_executor() noexcept { return socket_.get_executor(); }
  boost::asio::ip::tcp::socket& socket() { return socket_; }
  // Once connected: no Nagle, stamps on, and non-blocking (reads go through receive_stamped).
  void prepare() {
    boost::system::error_code ignored;
    socket_.set_option(boost::asio::ip::tcp::no_delay(true), ignored);
    enable_receive_timestamps(socket_.native_handle());
    socket_.non_blocking(true, ignored);
  }
  // The last read that returned bytes: for a message Beast has just handed over, the read
  // that completed it (Beast reads only when what it holds is not yet a whole message).
  const Received& last_read() const { return last_read_; }

  // AsyncReadStream: reads into the first non-empty buffer once the socket is readable.
  template <class MutableBufferSequence, class ReadHandler>
  auto async_read_some(const MutableBufferSequence& buffers, ReadHandler&& handler) {
    return boost::asio::async_initiate<ReadHandler, void(boost::system::error_code, std::size_t)>(
        [this](auto completion, const MutableBufferSequence& into) {
          // (this-> spelled out: clang 14 takes the capture for unused in a generic lambda)
          this->wait_and_read(first_buffer(into), std::move(completion));
        },
        handler, buffers);
  }

  // AsyncWriteStream: the socket's own.
  template <class ConstBufferSequence, class WriteHandler>
  auto async_write_some(const ConstBufferSequence& buffers, WriteHandler&& handler) {
    return socket_.async_write_some(buffers, std::forward<WriteHandler>(handler));
  }

 private:
  template <class MutableBufferSequence>
  static std::span<char> first_buffer(const MutableBufferSequence& buffers) {
    for (auto it = boost::asio::buffer_sequence_begin(buffers); it != boost::asio::buffer_sequence_end(buffers); ++it) {
      const boost::asio::mutable_buffer b(*it);
      if (b.size() > 0) return {static_cast<char*>(b.data()), b.size()};
    }
    return {};
  }

  // Always completes from a handler of the socket's, never inside the initiating call.
  template <class Handler>
  void wait_and_read(std::span<char> into, Handler handler) {
    socket_.async_wait(boost::asio::ip::tcp::socket::wait_read,
                       [this, into, handler = std::move(handler)](boost::system::error_code ec) mutable {
                         if (ec) return handler(ec, std::size_t{0});
                         if (into.empty()) return handler(ec, std::size_t{0});
                         for (;;) {
                           const Received got = receive_stamped(socket_.native_handle(), into);
                           if (got.bytes > 0) {
                             last_read_ = got;
                             return handler(ec, static_cast<std::size_t>(got.bytes));
                           }
                           if (got.bytes == 0) return handler(boost::asio::error::eof, std::size_t{0});
                           if (got.error == EINTR) continue;
                           if (got.error == EAGAIN || got.error == EWOULDBLOCK)
                             return wait_and_read(into, std::move(handler));  // woken with nothing to read
                           return handler(boost::system::error_code(got.error, boost::system::system_category()),
                                          std::size_t{0});
                         }
                       });
  }

  boost::asio::ip::tcp::socket socket_;
  Received last_read_;
};

// What Beast's WebSocket stream does with its lowest layer, found by argument-dependent
// lookup: its closing handshake ends with teardown, a timeout closes the socket. The plain
// TCP socket's.
inline void beast_close_socket(StampedSocket& s) {
  boost::system::error_code ignored;
  s.socket().close(ignored);
}
inline void teardown(boost::beast::role_type role, StampedSocket& s, boost::system::error_code& ec) {
  boost::beast::websocket::teardown(role, s.socket(), ec);
}
template <class TeardownHandler>
void async_teardown(boost::beast::role_type role, StampedSocket& s, TeardownHandler&& handler) {
  boost::beast::websocket::async_teardown(role, s.socket(), std::forward<TeardownHandler>(handler));
}

}  // namespace avspeech
