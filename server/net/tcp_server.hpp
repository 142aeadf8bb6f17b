#pragma once
// Accepts TCP connections on any number of addresses and runs one TcpSession per client, all
// on the caller's io_context (one network thread); the ConnectionRegistry counts them with
// every other connection.
//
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
#include "server/net/connection_registry.hpp"
#include "server/net/send_batch.hpp"
#include "server/net/tcp_session.hpp"

namespace avspeech {

class TcpServer final {
 public:
  // `batch_writes`: writes that start together go out together (SendBatch), where io_uring allows.
  TcpServer(boost::asio::io_context& io, ConnectionRegistry& registry, Logger& log, SessionLimits session_limits,
            bool batch_writes = true);
  ~TcpServer();

  // Binds and starts accepting; returns the bound endpoint (port 0 picks a free port).
  boost::asio::ip::tcp::endpoint listen(const HostPort& address);
  void stop();
  bool all_loopback() const;

 private:
  void accept(boost::asio::ip::tcp::acceptor& acceptor);
  void on_accepted(boost::asio::ip::tcp::socket socket);
  void on_accept_error(boost::asio::ip::tcp::acceptor& acceptor, const boost::system::error_code& ec);

  boost::asio::io_context& io_;
  ConnectionRegistry& registry_;
  Logger& log_;
  SessionLimits session_limits_;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::acceptor>> acceptors_;
  SendBatch batch_;  // the sessions' writes that start together go out together
  bool batch_writes_;
  int reserve_fd_ = -1;
  bool stopped_ = false;
};

}  // namespace avspeech
