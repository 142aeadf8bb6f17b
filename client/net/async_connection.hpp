#pragma once
// A TCP connection to avspeechd on a given io_context, beside the client core (AsyncLink:
// hello, clock, writes, reconnection): it connects, writes what the ProtocolClient has as one
// byte stream, and reads with the kernel's receive stamps, so t4 of a clock reply (and the
// arrival of any message) is when the bytes reached the socket, not when this thread got
// round to them. The display's link, the benchmarks' light displays and their control
// connection all use it.
//
// Its handlers refer to it: destroy it only once its io_context runs no more of them
// (stopped, or run out of work after close()).
#include <span>
#include <string>
#include <vector>

#include "client/net/async_link.hpp"

namespace avspeech {

class AsyncConnection final : public AsyncLink {
 public:
  struct Options : AsyncLink::Options {
    // A read buffer shared by the connections of one thread (each uses it only within its
    // own handler); empty: one of its own.
    std::span<char> read_buffer;
  };

  AsyncConnection(boost::asio::io_context& io, Options options, Listener& listener);
  ~AsyncConnection() override;

 private:
  // AsyncLink
  void open(const HostPort& address, std::uint64_t generation) override;
  bool begin_write(std::uint64_t generation) override;
  void shut() override;

  void on_connected(std::uint64_t generation);
  void wait_readable();
  void on_readable(std::uint64_t generation);
  std::span<char> buffer() { return read_buffer_.empty() ? std::span<char>(own_buffer_) : read_buffer_; }

  boost::asio::ip::tcp::socket socket_;
  std::span<char> read_buffer_;
  std::vector<char> own_buffer_;
  std::string writing_;  // the bytes of the write in progress
};

}  // namespace avspeech
