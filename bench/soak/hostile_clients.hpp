#pragma once
// The hostile part of the soak: short-lived raw connections that misbehave, each kind on its
// own period, all on the soak's io_context. Each connection owns itself (shared_ptr in its
// handlers) and ends on its own; nothing here waits for the server.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

namespace avspeech::soak {

struct HostileCounts {
  std::uint64_t non_readers = 0;  // ask (list_voices, events) and never read
  std::uint64_t garbage = 0;      // random bytes
  std::uint64_t idle = 0;         // connect and say nothing
  std::uint64_t half_frames = 0;  // hello, then a frame begun and never finished
  std::uint64_t wrong_tokens = 0;
};

class HostileClients {
 public:
  HostileClients(boost::asio::io_context& io, boost::asio::ip::tcp::endpoint server, double rate_scale);
  void start();
  void stop();
  const HostileCounts& counts() const { return counts_; }

 private:
  void every(std::chrono::milliseconds period, void (HostileClients::*spawn)());
  void spawn_non_reader();
  void spawn_garbage();
  void spawn_idle();
  void spawn_half_frame();
  void spawn_wrong_token();
  // Connects a socket, sends `bytes`, and closes it after `hold` (reading nothing, or
  // reading and discarding whatever comes when `drain`).
  void connection(std::string bytes, std::chrono::milliseconds hold, bool drain);

  boost::asio::io_context& io_;
  boost::asio::ip::tcp::endpoint server_;
  double rate_scale_;
  bool stopped_ = false;
  std::uint64_t random_ = 0x9E3779B97F4A7C15ull;
  HostileCounts counts_;
};

}  // namespace avspeech::soak
