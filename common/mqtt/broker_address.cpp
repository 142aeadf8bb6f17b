#include "common/mqtt/broker_address.hpp"

#include <charconv>
#include <stdexcept>

namespace avspeech::mqtt {

std::string BrokerAddress::url() const {
  const bool ipv6 = host.find(':') != std::string::npos;
  return std::string(tls ? "mqtts://" : "mqtt://") + (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

BrokerAddress parse_broker_url(std::string_view url) {
  BrokerAddress address;
  std::string_view rest;
  if (url.starts_with("mqtt://")) {
    rest = url.substr(7);
  } else if (url.starts_with("mqtts://")) {
    rest = url.substr(8);
    address.tls = true;
    address.port = 8883;
  } else {
    throw std::invalid_argument("broker URL \"" + std::string(url) + "\" must start with mqtt:// or mqtts://");
  }
  if (rest.ends_with('/')) rest.remove_suffix(1);
  if (rest.find('@') != std::string_view::npos)
    throw std::invalid_argument("the broker URL must not carry credentials: use mqtt-username and mqtt-password-file");
  if (rest.find('/') != std::string_view::npos)
    throw std::invalid_argument("broker URL \"" + std::string(url) + "\" has a path; only HOST[:PORT] is allowed");
  std::string_view port;
  if (rest.starts_with('[')) {  // [IPv6]:port
    const auto close = rest.find(']');
    if (close == std::string_view::npos) throw std::invalid_argument("broker URL: unclosed [ in the host");
    address.host = std::string(rest.substr(1, close - 1));
    rest = rest.substr(close + 1);
    if (rest.starts_with(':')) port = rest.substr(1);
    else if (!rest.empty()) throw std::invalid_argument("broker URL: unexpected text after the host");
  } else {
    const auto colon = rest.rfind(':');
    address.host = std::string(rest.substr(0, colon));
    if (colon != std::string_view::npos) port = rest.substr(colon + 1);
  }
  if (address.host.empty()) throw std::invalid_argument("broker URL \"" + std::string(url) + "\" has no host");
  if (!port.empty()) {
    int value = 0;
    const auto [end, error] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (error != std::errc() || end != port.data() + port.size() || value < 1 || value > 65535)
      throw std::invalid_argument("broker URL \"" + std::string(url) + "\": bad port");
    address.port = value;
  }
  return address;
}

}  // namespace avspeech::mqtt
