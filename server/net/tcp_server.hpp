#pragma once
// Accepts TCP connections on any number of addresses and runs one Session per client, all
// on the caller's io_context (one network thread).
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/host_port.hpp"
#include "server/net/session.hpp"

namespace avspeech {

class TcpServer final : public ClientHandler {
 public:
  TcpServer(boost::asio::io_context& io, ClientHandler& handler, Logger& log, SessionLimits limits,
            std::size_t max_connections);

  // Binds and starts accepting; returns the bound endpoint (port 0 picks a free port).
  boost::asio::ip::tcp::endpoint listen(const HostPort& address);
  void stop();
  std::size_t connections() const { return sessions_.size(); }
  bool all_loopback() const;

 private:
  void accept(boost::asio::ip::tcp::acceptor& acceptor);
  void on_message(ClientLink& link, const v1::Envelope& message) override { handler_.on_message(link, message); }
  void on_disconnect(ClientLink& link) override;

  boost::asio::io_context& io_;
  ClientHandler& handler_;
  Logger& log_;
  SessionLimits limits_;
  std::size_t max_connections_;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::acceptor>> acceptors_;
  std::map<std::uint64_t, std::shared_ptr<Session>> sessions_;
  std::uint64_t next_id_ = 1;
  bool stopped_ = false;
};

}  // namespace avspeech
