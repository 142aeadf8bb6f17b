#pragma once
// Who may connect (docs/protocol.md section 4): a hello's protocol version and role, its
// token (compared in constant time, guessing throttled per address, TokenGuard) and the
// limit on clients without the token, which a token holder does not count against.
#include "common/log.hpp"
#include "server/service/clients.hpp"
#include "server/service/service_options.hpp"
#include "server/service/token_guard.hpp"

namespace avspeech {

class Admission {
 public:
  Admission(const ServiceOptions& options, Clients& clients, Logger& log);

  // Admits the client (its role and rights set, its link told) and returns true, or refuses
  // it: sends the Error, closes its connection and returns false.
  bool admit(ServiceClient& client, const v1::Hello& hello);

 private:
  // Sends the Error and closes; true if the hello is refused. Sets holds_token.
  bool refuse(ServiceClient& client, const v1::Hello& hello);

  const ServiceOptions& options_;
  Clients& clients_;
  Logger& log_;
  TokenGuard token_guard_;
};

}  // namespace avspeech
