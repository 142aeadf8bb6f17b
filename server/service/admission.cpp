#include "server/service/admission.hpp"

#include "common/protocol_constants.hpp"
#include "server/service/reply.hpp"

namespace avspeech {

Admission::Admission(const ServiceOptions& options, Clients& clients, Logger& log)
    : options_(options), clients_(clients), log_(log), token_guard_(options.token_guard) {}

bool Admission::admit(ServiceClient& client, const v1::Hello& hello) {
  if (refuse(client, hello)) return false;
  ClientLink& link = *client.link;
  clients_.admit(client, hello.role(), hello.client_name());
  link.admit();
  // Calibration clicks interrupt nobody's speech but are heard by everyone: a display may
  // ask for them only with what a control client would need.
  client.may_calibrate = client.role == v1::ROLE_CONTROL ||
                         (!hello.token().empty() && (!options_.require_token_for_control || client.holds_token));
  log_.peer(link.address(), LogLevel::info,
            link.peer() + ": " + (client.role == v1::ROLE_DISPLAY ? "display" : "control") + " \"" +
                printable(client.name, 128) + "\" connected");
  return true;
}

bool Admission::refuse(ServiceClient& client, const v1::Hello& hello) {
  ClientLink& link = *client.link;
  const auto refuse = [&](v1::ErrorCode code, const std::string& why) {
    send_error(link, code, why);
    link.close_after_flush();
    return true;
  };
  if (hello.protocol_version() != protocol::kVersion)
    return refuse(v1::ERROR_VERSION_MISMATCH, "this server speaks protocol version " +
                                                  std::to_string(protocol::kVersion) + ", the client " +
                                                  std::to_string(hello.protocol_version()));
  if (hello.role() != v1::ROLE_DISPLAY && hello.role() != v1::ROLE_CONTROL)
    return refuse(v1::ERROR_BAD_MESSAGE, "hello must name a role: ROLE_DISPLAY or ROLE_CONTROL");
  const bool needs_token = hello.role() == v1::ROLE_CONTROL ? options_.require_token_for_control
                                                            : options_.require_token_for_display;
  // A token that is sent is checked, also where it is not needed (a display that may watch
  // without one): it decides calibration rights, so guessing it is throttled all the same.
  if (!options_.token.empty() && !hello.token().empty()) {
    const auto now = TokenGuard::Clock::now();
    if (const auto wait = token_guard_.wait(link.address(), now); wait.count() > 0) {
      log_.peer(link.address(), LogLevel::debug, link.peer() + ": token not checked, throttled after failed attempts");
      if (needs_token)
        return refuse(v1::ERROR_UNAUTHORIZED, "too many failed token attempts from this address; try again in " +
                                                  std::to_string((wait.count() + 999) / 1000) + " s");
    } else if (tokens_equal(hello.token(), options_.token)) {
      client.holds_token = true;
      token_guard_.succeeded(link.address());
    } else {
      const auto penalty = token_guard_.failed(link.address(), now);
      log_.peer(link.address(), LogLevel::warning,
                link.peer() + ": wrong token" +
                    (penalty.count() > 0 ? "; its tokens are not checked for " + std::to_string(penalty.count()) + " ms"
                                         : ""));
      if (needs_token) return refuse(v1::ERROR_UNAUTHORIZED, "wrong access token");
    }
  }
  if (needs_token && !client.holds_token) {
    log_.peer(link.address(), LogLevel::warning, link.peer() + ": refused, no token");
    return refuse(v1::ERROR_UNAUTHORIZED, "this server needs an access token");
  }
  if (!client.holds_token && clients_.admitted_without_token() >= options_.max_clients) {
    log_.peer(link.address(), LogLevel::warning, link.peer() + ": refused, connection limit reached");
    return refuse(v1::ERROR_TOO_MANY_CONNECTIONS, "the server has " +
                                                      std::to_string(clients_.admitted_without_token()) +
                                                      " connections, its limit");
  }
  return false;
}

}  // namespace avspeech
