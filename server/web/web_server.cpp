#include "server/web/web_server.hpp"

#include <stdexcept>

#include "server/net/listening.hpp"

#include "server/web/websocket_session.hpp"

namespace avspeech::web {

namespace asio = boost::asio;
using asio::ip::tcp;

WebServer::WebServer(asio::io_context& io, ConnectionRegistry& registry, Logger& log, SessionLimits session_limits,
                     WebOptions options)
    : io_(io), registry_(registry), log_(log), session_limits_(session_limits), options_(std::move(options)),
      files_(options_.roots) {
  for (const auto& [name, text] : options_.faces) files_.add_text("/face/" + name, text, "text/plain; charset=utf-8");
}

tcp::endpoint WebServer::listen(const HostPort& address) {
  auto acceptor = open_listening(io_, address, "listen for the web");
  const tcp::endpoint bound = acceptor->local_endpoint();
  acceptors_.push_back(std::move(acceptor));
  accept(*acceptors_.back());
  return bound;
}

bool WebServer::all_loopback() const { return avspeech::all_loopback(acceptors_); }

bool WebServer::origin_allowed(std::string_view origin, std::string_view host) const {
  if (origin.empty()) return true;  // not a browser: like any TCP client, the token decides
  if (origin == "http://" + std::string(host) || origin == "https://" + std::string(host)) return true;
  for (const auto& allowed : options_.allowed_origins)
    if (origin == allowed) return true;
  return false;
}

void WebServer::accept(tcp::acceptor& acceptor) {
  acceptor.async_accept([this, &acceptor](boost::system::error_code ec, tcp::socket socket) {
    if (stopped_ || ec == asio::error::operation_aborted) return;
    if (ec) {
      // Out of descriptors: the TCP server's backoff applies here too.
      log_.peer("accept", LogLevel::warning, "web accept: " + ec.message());
      auto timer = std::make_shared<asio::steady_timer>(io_, registry_.limits().accept_backoff);
      timer->async_wait([this, timer, &acceptor](boost::system::error_code wait_ec) {
        if (!wait_ec && !stopped_) accept(acceptor);
      });
      return;
    }
    if (*page_connections_ >= static_cast<int>(options_.max_page_connections)) {
      log_.peer("accept", LogLevel::warning, "web: " + std::to_string(*page_connections_) +
                                                 " page connections open, the limit; refusing one");
      boost::system::error_code ignored;
      socket.close(ignored);
    } else {
      // The counter goes down when the session (and every handler holding it) is gone.
      ++*page_connections_;
      std::shared_ptr<void> count(nullptr, [n = page_connections_](void*) { --*n; });
      auto session = std::make_shared<HttpSession>(
          std::move(socket), files_,
          [this](std::string_view origin, std::string_view host) { return origin_allowed(origin, host); },
          [this, count](boost::beast::tcp_stream stream, UpgradeRequest request) {
            on_upgrade(std::move(stream), std::move(request));
          },
          options_.http, log_);
      session->start();
    }
    accept(acceptor);
  });
}

void WebServer::on_upgrade(boost::beast::tcp_stream stream, UpgradeRequest request) {
  auto session = std::make_shared<WebSocketSession>(std::move(stream), registry_.next_id(), registry_, log_,
                                                    session_limits_, options_.idle_timeout);
  if (!registry_.add(session)) return session->close();
  session->start(std::move(request));
}

void WebServer::stop() {
  stopped_ = true;
  for (auto& a : acceptors_) {
    boost::system::error_code ignored;
    a->close(ignored);
  }
}

}  // namespace avspeech::web
