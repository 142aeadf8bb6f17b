#include "server/service/admission.hpp"

#include "common/protocol_constants.hpp"
#include "server/service/reply.hpp"

namespace avspeech {

Admission::Admission(boost::asio::io_context& io, const ServiceOptions& options, Clients& clients, Logger& log)
    : io_(io), options_(options), clients_(clients), log_(log), token_guard_(options.token_guard) {}

bool Admission::admit(ServiceClient& client, const v1::Hello& hello) {
  if (held_.count(client.id())) return false;  // its refusal is on its way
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

void Admission::forget(std::uint64_t link_id) {
  const auto it = held_.find(link_id);
  if (it == held_.end()) return;
  token_guard_.released(it->second.address);
  held_.erase(it);  // its timer is cancelled with it
}

void Admission::hold(ClientLink& link, std::chrono::milliseconds hold, std::string why) {
  // The link lives until its disconnect, which forget()s it (and cancels the timer) first.
  auto timer = std::make_unique<boost::asio::steady_timer>(io_, hold);
  timer->async_wait([this, &link, id = link.link_id(), why = std::move(why)](boost::system::error_code ec) {
    if (ec) return;
    const auto it = held_.find(id);
    if (it == held_.end()) return;
    send_error(link, v1::ERROR_UNAUTHORIZED, why);
    link.close_after_flush();
    forget(id);
  });
  held_.emplace(link.link_id(), Held{link.address(), std::move(timer)});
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
  // without one): it decides calibration rights. A right one is always taken at once.
  if (!options_.token.empty() && !hello.token().empty()) {
    if (tokens_equal(hello.token(), options_.token)) {
      client.holds_token = true;
    } else {
      const auto earned = token_guard_.failed(link.address(), TokenGuard::Clock::now());
      const bool held = needs_token && earned.count() > 0 && token_guard_.hold(link.address());
      log_.peer(link.address(), LogLevel::warning,
                link.peer() + ": wrong token" + (held ? "; refused in " + std::to_string(earned.count()) + " ms" : ""));
      if (held) {
        hold(link, earned, "wrong access token");
        return true;
      }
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
