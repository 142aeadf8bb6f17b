#include "client/net/tcp_connect.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

void async_connect_tcp(tcp::socket& socket, tcp::resolver& resolver, const HostPort& address,
                       const std::string& server_text, std::function<bool()> wanted,
                       std::function<void(const std::string& failure)> done) {
  auto connected = [server_text, done](boost::system::error_code ec) {
    done(ec ? "cannot connect to " + server_text + ": " + ec.message() : std::string());
  };
  boost::system::error_code not_numeric;
  const auto ip = asio::ip::make_address(address.host, not_numeric);
  if (!not_numeric) return socket.async_connect(tcp::endpoint(ip, address.port), std::move(connected));
  resolver.async_resolve(address.host, std::to_string(address.port),
                         [&socket, server_text, wanted = std::move(wanted), done, connected = std::move(connected)](
                             boost::system::error_code ec, tcp::resolver::results_type found) {
                           if (!wanted()) return;
                           if (ec) return done("cannot resolve " + server_text + ": " + ec.message());
                           asio::async_connect(socket, found,
                                               [connected](boost::system::error_code e, const tcp::endpoint&) { connected(e); });
                         });
}

}  // namespace avspeech
