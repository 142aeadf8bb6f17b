#pragma once
// How the tests' clients connect: a role, a name saying which test and which side it is
// ("<test> display" or "<test> control" in the server's log), and the rest as asked.
#include <string>
#include <string_view>

#include "client/net/server_connection.hpp"

namespace avspeech::test {

inline ServerConnection::Options client_options(v1::Role role, std::string_view test_name,
                                                WireFormat format = WireFormat::binary, std::string token = {}) {
  ServerConnection::Options o;
  o.role = role;
  o.name = std::string(test_name) + (role == v1::ROLE_DISPLAY ? " display" : " control");
  o.format = format;
  o.token = std::move(token);
  return o;
}

}  // namespace avspeech::test
