#include "server/net/listening.hpp"

#include <stdexcept>

#include "common/socket_receive.hpp"

namespace avspeech {

using boost::asio::ip::tcp;

std::unique_ptr<tcp::acceptor> open_listening(boost::asio::io_context& io, const HostPort& address,
                                              const std::string& what, const std::string& when_taken,
                                              bool non_blocking) {
  tcp::resolver resolver(io);
  const auto results = resolver.resolve(address.host, std::to_string(address.port),
                                        tcp::resolver::passive | tcp::resolver::numeric_service);
  if (results.empty()) throw std::runtime_error("cannot resolve " + address.text());
  const tcp::endpoint endpoint = *results.begin();
  auto acceptor = std::make_unique<tcp::acceptor>(io);
  acceptor->open(endpoint.protocol());
  acceptor->set_option(tcp::acceptor::reuse_address(true));
  if (non_blocking) acceptor->non_blocking(true);
  boost::system::error_code ec;
  acceptor->bind(endpoint, ec);
  if (ec == boost::asio::error::address_in_use)
    throw std::runtime_error("cannot " + what + " on " + address.text() + ": " + ec.message() +
                             " (another avspeechd on this machine? " + when_taken + ")");
  if (ec) throw std::runtime_error("cannot " + what + " on " + address.text() + ": " + ec.message());
  acceptor->listen(boost::asio::socket_base::max_listen_connections);
  // Receive stamps from the start (accepted sockets inherit them): the kernel stamps packets
  // only while some socket asks, and it turns that on in deferred work when the first one
  // does. Asked for first at accept, a busy machine could still be without it at the first
  // clock request, whose t2 then fell back to when the bytes were read, after however long
  // the server took.
  enable_receive_timestamps(acceptor->native_handle());
  return acceptor;
}

bool all_loopback(const std::vector<std::unique_ptr<tcp::acceptor>>& acceptors) {
  for (const auto& a : acceptors)
    if (!a->local_endpoint().address().is_loopback()) return false;
  return true;
}

}  // namespace avspeech
