#pragma once
// Listening sockets, as the TCP and the web listeners both open them: the address resolved
// (numeric port, passive), address reuse, bound and listening. Throws std::runtime_error
// naming `what` and the address when it cannot, and, when the address is taken, what to do:
// `when_taken` (another avspeechd on the machine is the usual reason).
#include <memory>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/host_port.hpp"

namespace avspeech {

// `non_blocking`: accept without blocking (the TCP listener's reserve descriptor needs it).
std::unique_ptr<boost::asio::ip::tcp::acceptor> open_listening(boost::asio::io_context& io, const HostPort& address,
                                                               const std::string& what, const std::string& when_taken,
                                                               bool non_blocking = false);

bool all_loopback(const std::vector<std::unique_ptr<boost::asio::ip::tcp::acceptor>>& acceptors);

}  // namespace avspeech
