#pragma once
// Accepts TCP connections on any number of addresses and runs one Session per client, all
// on the caller's io_context (one network thread).
//
// Peers that have not said hello yet are counted apart: at most max_unauthenticated of them,
// and a newcomer pushes out the oldest, so idle sockets can never keep a real client out.
// Running out of descriptors pauses accepting for a moment (never a busy loop); a reserve
// descriptor lets the server still take and close the waiting connection, so that its
// client hears "no" instead of hanging.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/host_port.hpp"
#include "server/net/session.hpp"

namespace avspeech {

struct ConnectionLimits {
  std::size_t max_unauthenticated = 64;  // connections without an accepted hello
  std::size_t max_sockets = 4096 + 64 + 16;  // all connections: past it new ones are closed at once
  std::chrono::milliseconds accept_backoff{100};  // after an accept failure (out of descriptors)
};

class TcpServer final : public ClientHandler {
 public:
  TcpServer(boost::asio::io_context& io, ClientHandler& handler, Logger& log, SessionLimits session_limits,
            ConnectionLimits limits);
  ~TcpServer() override;

  // Binds and starts accepting; returns the bound endpoint (port 0 picks a free port).
  boost::asio::ip::tcp::endpoint listen(const HostPort& address);
  void stop();
  std::size_t connections() const { return sessions_.size(); }
  bool all_loopback() const;

 private:
  void accept(boost::asio::ip::tcp::acceptor& acceptor);
  void on_accepted(boost::asio::ip::tcp::socket socket);
  void on_accept_error(boost::asio::ip::tcp::acceptor& acceptor, const boost::system::error_code& ec);
  void on_message(ClientLink& link, const v1::Envelope& message) override;
  void on_disconnect(ClientLink& link) override;

  boost::asio::io_context& io_;
  ClientHandler& handler_;
  Logger& log_;
  SessionLimits session_limits_;
  ConnectionLimits limits_;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::acceptor>> acceptors_;
  std::map<std::uint64_t, std::shared_ptr<Session>> sessions_;
  std::map<std::uint64_t, Session*> unauthenticated_;  // by id, so the oldest first
  std::uint64_t next_id_ = 1;
  int reserve_fd_ = -1;
  bool stopped_ = false;
};

}  // namespace avspeech
