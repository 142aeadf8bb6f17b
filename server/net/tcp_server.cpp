#include "server/net/tcp_server.hpp"

#include <stdexcept>

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

TcpServer::TcpServer(asio::io_context& io, ClientHandler& handler, Logger& log, SessionLimits limits,
                     std::size_t max_connections)
    : io_(io), handler_(handler), log_(log), limits_(limits), max_connections_(max_connections) {}

tcp::endpoint TcpServer::listen(const HostPort& address) {
  tcp::resolver resolver(io_);
  const auto results = resolver.resolve(address.host, std::to_string(address.port),
                                        tcp::resolver::passive | tcp::resolver::numeric_service);
  if (results.empty()) throw std::runtime_error("cannot resolve " + address.text());
  const tcp::endpoint endpoint = *results.begin();
  auto acceptor = std::make_unique<tcp::acceptor>(io_);
  acceptor->open(endpoint.protocol());
  acceptor->set_option(tcp::acceptor::reuse_address(true));
  boost::system::error_code ec;
  acceptor->bind(endpoint, ec);
  if (ec) throw std::runtime_error("cannot listen on " + address.text() + ": " + ec.message());
  acceptor->listen(asio::socket_base::max_listen_connections);
  const tcp::endpoint bound = acceptor->local_endpoint();
  acceptors_.push_back(std::move(acceptor));
  accept(*acceptors_.back());
  return bound;
}

bool TcpServer::all_loopback() const {
  for (const auto& a : acceptors_)
    if (!a->local_endpoint().address().is_loopback()) return false;
  return true;
}

void TcpServer::accept(tcp::acceptor& acceptor) {
  acceptor.async_accept([this, &acceptor](boost::system::error_code ec, tcp::socket socket) {
    if (stopped_) return;
    if (ec) {
      log_.warn("accept: " + ec.message());
      if (ec == asio::error::operation_aborted) return;
    } else {
      auto session = std::make_shared<Session>(std::move(socket), next_id_++, *this, log_, limits_);
      if (sessions_.size() >= max_connections_) {
        v1::Envelope e;
        e.mutable_error()->set_code(v1::ERROR_TOO_MANY_CONNECTIONS);
        e.mutable_error()->set_message("the server has " + std::to_string(sessions_.size()) +
                                       " connections, its limit");
        log_.warn("refusing " + session->peer() + ": connection limit reached");
        session->reject(e);
      } else {
        sessions_.emplace(session->link_id(), session);
        log_.debug("connection from " + session->peer());
        session->start();
      }
    }
    accept(acceptor);
  });
}

void TcpServer::on_disconnect(ClientLink& link) {
  auto it = sessions_.find(link.link_id());
  if (it == sessions_.end()) return;  // a refused connection
  auto keep = it->second;             // the session outlives this call
  sessions_.erase(it);
  handler_.on_disconnect(link);
}

void TcpServer::stop() {
  stopped_ = true;
  for (auto& a : acceptors_) {
    boost::system::error_code ignored;
    a->close(ignored);
  }
  auto sessions = sessions_;
  for (auto& [id, session] : sessions) session->close_after_flush();
}

}  // namespace avspeech
