#pragma once
// Connects a TCP socket to HOST:PORT on its io_context, resolving the host unless it is
// numeric (a resolver's work runs on a thread of its own). Shared by the client transports.
#include <functional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/host_port.hpp"

namespace avspeech {

// `done` gets "" once connected, else what failed ("cannot connect to SERVER: ..." or
// "cannot resolve SERVER: ...", SERVER being `server_text`). `wanted` is asked once the host
// is resolved: false (the caller has moved on to another connection, whose socket this may
// now be) ends the attempt there, without calling `done`.
void async_connect_tcp(boost::asio::ip::tcp::socket& socket, boost::asio::ip::tcp::resolver& resolver,
                       const HostPort& address, const std::string& server_text, std::function<bool()> wanted,
                       std::function<void(const std::string& failure)> done);

}  // namespace avspeech
