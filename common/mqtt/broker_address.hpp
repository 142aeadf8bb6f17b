#pragma once
// Where an MQTT broker is: parsed from a URL, mqtt://HOST[:PORT] (plain TCP, port 1883) or
// mqtts://HOST[:PORT] (TLS, port 8883). Credentials never go in the URL: they would end up
// in logs and on command lines.
#include <string>
#include <string_view>

namespace avspeech::mqtt {

struct BrokerAddress {
  bool tls = false;
  std::string host;
  int port = 1883;
  std::string url() const;  // as parsed, for logs
};

// Throws std::invalid_argument with the reason.
BrokerAddress parse_broker_url(std::string_view url);

}  // namespace avspeech::mqtt
