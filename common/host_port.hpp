#pragma once
// "HOST:PORT" addresses, as --listen and --server take them.
#include <cstdint>
#include <string>

namespace avspeech {

struct HostPort {
  std::string host;
  std::uint16_t port = 0;
  std::string text() const;
};

// "127.0.0.1:5710", "[::1]:5710", "0.0.0.0:5710", "localhost:5710", ":5710" (all
// addresses). Throws std::invalid_argument with the reason.
HostPort parse_host_port(const std::string& text);

}  // namespace avspeech
