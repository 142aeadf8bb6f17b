#pragma once
// Who may connect (docs/protocol.md section 4): a hello's protocol version and role, its
// token (compared in constant time; a wrong one past a few is held before it is refused,
// TokenGuard) and the limit on clients without the token, which a token holder does not
// count against.
#include <map>
#include <memory>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>

#include "common/log.hpp"
#include "server/service/clients.hpp"
#include "server/service/service_options.hpp"
#include "server/service/token_guard.hpp"

namespace avspeech {

class Admission {
 public:
  Admission(boost::asio::io_context& io, const ServiceOptions& options, Clients& clients, Logger& log);

  // Admits the client (its role and rights set, its link told) and returns true, or refuses
  // it: sends the Error and closes its connection (at once, or after holding it: a wrong
  // token), and returns false. A connection being held is not heard again.
  bool admit(ServiceClient& client, const v1::Hello& hello);
  // Its connection ended: a refusal it was held for is dropped.
  void forget(std::uint64_t link_id);

 private:
  // Sends the Error and closes; true if the hello is refused. Sets holds_token.
  bool refuse(ServiceClient& client, const v1::Hello& hello);
  void hold(ClientLink& link, std::chrono::milliseconds hold, std::string why);

  struct Held {
    std::string address;
    std::unique_ptr<boost::asio::steady_timer> timer;
  };
  boost::asio::io_context& io_;
  const ServiceOptions& options_;
  Clients& clients_;
  Logger& log_;
  TokenGuard token_guard_;
  std::map<std::uint64_t, Held> held_;  // by link id: connections whose wrong token waits to be refused
};

}  // namespace avspeech
