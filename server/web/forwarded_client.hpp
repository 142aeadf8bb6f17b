#pragma once
// Who a reverse proxy says it forwards (--web-trusted-proxy): behind a proxy every browser
// has the proxy's address, which would put every client into one bucket for the limits per
// address. Only a request from a proxy the operator named is believed; from any other peer
// these headers can say anything and are ignored.
#include <optional>
#include <string>

#include "server/web/http_session.hpp"

namespace avspeech::web {

// The client's address from the last X-Forwarded-For entry (the one the nearest proxy
// wrote), else the last `for=` of Forwarded; nullopt when neither names an IP address
// ("unknown", an obfuscated name, nothing).
std::optional<std::string> forwarded_client(const UpgradeRequest& request);

}  // namespace avspeech::web
