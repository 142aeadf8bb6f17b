#pragma once
// Which requests the web listener answers (DNS rebinding): a browser sends the name it
// looked up as the Host header, so a page of another site whose name was made to resolve
// to this kiosk (a rebinding name) names that site, never this server. A request is served
// only when its Host is one the server answers to: a listen address (with its port), the
// loopback forms (localhost, 127.0.0.1, [::1]) and the names the operator gives
// (--web-host, and the hosts of --web-allowed-origin). An IP literal cannot be a rebinding
// name, so on a wildcard listener (0.0.0.0, ::) any address of the machine is accepted.
// The WebSocket is opened only by pages of the request's own (checked) origin, or of one
// listed.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/tcp.hpp>

namespace avspeech::web {

// A Host header taken apart: "name", "name:port", "1.2.3.4:port", "[::1]:port".
struct HostHeader {
  std::string host;               // lower case, without brackets
  std::optional<unsigned> port;   // 1..65535 when given
};
// nullopt for anything else (a bare IPv6 address, a port out of range, spaces, an empty name).
std::optional<HostHeader> parse_host_header(std::string_view text);

// The host of an origin ("https://kiosk.example.org:8443" → "kiosk.example.org"), lower case.
std::optional<std::string> origin_host(std::string_view origin);

class RequestPolicy {
 public:
  // `names`: host names besides the listen addresses and loopback (--web-host); the hosts of
  // `allowed_origins` count as such names too.
  RequestPolicy(std::vector<std::string> names, std::vector<std::string> allowed_origins);

  // A listener the server answers on (its bound address and port).
  void add_listener(const boost::asio::ip::tcp::endpoint& bound);

  bool host_allowed(std::string_view host) const;
  // The page's own origin (http(s):// + the request's Host, itself allowed), or one listed;
  // no Origin at all is not a browser, and the token alone decides.
  bool origin_allowed(std::string_view origin, std::string_view host) const;

 private:
  std::vector<std::string> names_;            // lower case
  std::vector<std::string> allowed_origins_;
  std::vector<boost::asio::ip::address> addresses_;
  std::vector<unsigned> ports_;
  bool wildcard_ = false;  // a listener on 0.0.0.0 or ::
};

}  // namespace avspeech::web
