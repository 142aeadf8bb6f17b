#include "server/web/web_server.hpp"

#include <algorithm>
#include <stdexcept>

#include "server/net/listening.hpp"

#include "server/web/forwarded_client.hpp"
#include "server/web/websocket_session.hpp"

namespace avspeech::web {

namespace asio = boost::asio;
using asio::ip::tcp;

WebServer::WebServer(asio::io_context& io, ConnectionRegistry& registry, Logger& log, SessionLimits session_limits,
                     WebOptions options)
    : io_(io), registry_(registry), log_(log), session_limits_(session_limits), options_(std::move(options)),
      files_(options_.roots), policy_(options_.hosts, options_.allowed_origins),
      pages_(std::make_shared<PageConnections>(options_.max_page_connections)) {
  for (const auto& [name, text] : options_.faces) files_.add_text("/face/" + name, text, "text/plain; charset=utf-8");
  for (const auto& [name, image] : options_.face_images) files_.add_text("/face/" + name + "/image", image.first, image.second);
  for (const auto& proxy : options_.trusted_proxies) trusted_proxies_.push_back(asio::ip::make_address(proxy));
}

tcp::endpoint WebServer::listen(const HostPort& address) {
  auto acceptor = open_listening(io_, address, "listen for the web",
                                 "give each its own web-listen port, or web-listen = none where no browser needs it");
  const tcp::endpoint bound = acceptor->local_endpoint();
  policy_.add_listener(bound);
  acceptors_.push_back(std::move(acceptor));
  accept(*acceptors_.back());
  return bound;
}

bool WebServer::all_loopback() const { return avspeech::all_loopback(acceptors_); }

void WebServer::accept(tcp::acceptor& acceptor) {
  acceptor.async_accept([this, &acceptor](boost::system::error_code ec, tcp::socket socket) {
    if (stopped_ || ec == asio::error::operation_aborted) return;
    if (ec) {
      // Out of descriptors: one is freed for the next try (an idle page connection, else a
      // connection without a hello), and the TCP server's backoff applies here too.
      if (!pages_->close_idlest()) registry_.free_one();
      log_.peer("accept", LogLevel::warning, "web accept: " + ec.message());
      auto timer = std::make_shared<asio::steady_timer>(io_, registry_.limits().accept_backoff);
      timer->async_wait([this, timer, &acceptor](boost::system::error_code wait_ec) {
        if (!wait_ec && !stopped_) accept(acceptor);
      });
      return;
    }
    std::make_shared<HttpSession>(
        std::move(socket), files_, policy_, pages_,
        [this](boost::beast::tcp_stream stream, UpgradeRequest request) {
          on_upgrade(std::move(stream), std::move(request));
        },
        options_.http, log_)
        ->start();
    accept(acceptor);
  });
}

void WebServer::on_upgrade(boost::beast::tcp_stream stream, UpgradeRequest request) {
  std::optional<std::string> forwarded;
  boost::system::error_code ec;
  const auto peer = stream.socket().remote_endpoint(ec);
  if (!ec && std::find(trusted_proxies_.begin(), trusted_proxies_.end(), peer.address()) != trusted_proxies_.end())
    forwarded = forwarded_client(request);
  auto session = std::make_shared<WebSocketSession>(std::move(stream), registry_.next_id(), registry_, log_,
                                                    session_limits_, options_.idle_timeout, std::move(forwarded));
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
