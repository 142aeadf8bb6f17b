#include "server/web/request_policy.hpp"

#include <algorithm>
#include <charconv>
#include "common/ascii.hpp"

namespace avspeech::web {

namespace {


bool name_character(char c) {
  return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' || c == '_' || c == ':';
}

// "8443" → 8443; nullopt for anything but 1..65535 in at most five digits.
std::optional<unsigned> parse_port(std::string_view digits) {
  if (digits.empty() || digits.size() > 5) return std::nullopt;
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
  if (ec != std::errc() || end != digits.data() + digits.size() || port == 0 || port > 65535) return std::nullopt;
  return port;
}

}  // namespace

std::optional<HostHeader> parse_host_header(std::string_view text) {
  HostHeader h;
  std::string_view port;
  if (text.starts_with('[')) {
    const auto close = text.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    h.host = ascii_lowercase(text.substr(1, close - 1));
    const std::string_view rest = text.substr(close + 1);
    if (!rest.empty()) {
      if (!rest.starts_with(':')) return std::nullopt;
      port = rest.substr(1);
      if (port.empty()) return std::nullopt;
    }
    boost::system::error_code ec;
    boost::asio::ip::make_address_v6(h.host, ec);  // brackets hold an IPv6 address, nothing else
    if (ec) return std::nullopt;
  } else {
    const auto colon = text.find(':');
    if (colon != std::string_view::npos && text.find(':', colon + 1) != std::string_view::npos)
      return std::nullopt;  // a bare IPv6 address: not a Host
    h.host = ascii_lowercase(text.substr(0, colon));
    if (colon != std::string_view::npos) {
      port = text.substr(colon + 1);
      if (port.empty()) return std::nullopt;
    }
  }
  if (h.host.empty() || !std::all_of(h.host.begin(), h.host.end(), name_character)) return std::nullopt;
  if (!port.empty()) {
    h.port = parse_port(port);
    if (!h.port) return std::nullopt;
  }
  return h;
}

std::optional<std::string> origin_host(std::string_view origin) {
  const auto scheme = origin.find("://");
  if (scheme == std::string_view::npos) return std::nullopt;
  std::string_view authority = origin.substr(scheme + 3);
  authority = authority.substr(0, authority.find('/'));
  const auto parsed = parse_host_header(authority);
  if (!parsed) return std::nullopt;
  return parsed->host;
}

RequestPolicy::RequestPolicy(std::vector<std::string> names, std::vector<std::string> allowed_origins)
    : allowed_origins_(std::move(allowed_origins)) {
  for (const auto& name : names) {
    // A name may be given with a port (as a Host reads); the port does not matter for it.
    const auto parsed = parse_host_header(name);
    names_.push_back(parsed ? parsed->host : ascii_lowercase(name));
  }
  for (const auto& origin : allowed_origins_)
    if (const auto host = origin_host(origin)) names_.push_back(*host);
}

void RequestPolicy::add_listener(const boost::asio::ip::tcp::endpoint& bound) {
  addresses_.push_back(bound.address());
  ports_.push_back(bound.port());
  if (bound.address().is_unspecified()) wildcard_ = true;
}

bool RequestPolicy::host_allowed(std::string_view text) const {
  const auto h = parse_host_header(text);
  if (!h) return false;
  // A name the operator gave is theirs, whatever port a proxy in front shows.
  if (std::find(names_.begin(), names_.end(), h->host) != names_.end()) return true;
  if (h->port && std::find(ports_.begin(), ports_.end(), *h->port) == ports_.end()) return false;
  if (h->host == "localhost") return true;
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(h->host, ec);
  if (ec) return false;  // a name nobody gave: a rebinding name, or a mistake
  if (address.is_loopback() || wildcard_) return true;
  return std::find(addresses_.begin(), addresses_.end(), address) != addresses_.end();
}

bool RequestPolicy::origin_allowed(std::string_view origin, std::string_view host) const {
  if (origin.empty()) return true;  // not a browser: like any TCP client, the token decides
  if (std::find(allowed_origins_.begin(), allowed_origins_.end(), origin) != allowed_origins_.end()) return true;
  if (!host_allowed(host)) return false;
  return origin == "http://" + std::string(host) || origin == "https://" + std::string(host);
}

}  // namespace avspeech::web
