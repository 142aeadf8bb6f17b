#pragma once
// The clients the speech service knows: one record per connection, from its first message to
// its end, and the two ways of reaching many of them at once (displays, control clients).
#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "server/net/client_link.hpp"

namespace avspeech {

// One connection as the service sees it. Until its hello is accepted it has no role.
struct ServiceClient {
  ClientLink* link = nullptr;
  v1::Role role = v1::ROLE_UNSPECIFIED;
  std::string name;
  bool subscribed = false;     // gets utterance events (Subscribe)
  bool word_events = false;    // and one event per word (Subscribe.words)
  bool may_calibrate = false;  // control clients, and displays that presented the control token
  bool holds_token = false;

  std::uint64_t id() const { return link->link_id(); }
  bool admitted() const { return role != v1::ROLE_UNSPECIFIED; }
};

class Clients {
 public:
  // The record of this connection; made at its first message.
  ServiceClient& of(ClientLink& link);
  // Its hello was accepted with this role.
  void admit(ServiceClient& client, v1::Role role, std::string name);
  // Its connection ended. Unknown ids are ignored.
  void remove(std::uint64_t link_id);
  const ServiceClient* find(std::uint64_t link_id) const;

  std::size_t size() const { return clients_.size(); }
  // Admitted clients that do not hold the token: what --max-connections bounds.
  std::size_t admitted_without_token() const { return admitted_without_token_; }

  // To every display, encoded once for all of them.
  void broadcast_to_displays(const v1::Envelope& message);
  // To each control client that `wants` it. Safe while sending: a send never removes a
  // client before it returns (ClientLink).
  void send_to_controls(const v1::Envelope& message, const std::function<bool(const ServiceClient&)>& wants);

 private:
  std::map<std::uint64_t, ServiceClient> clients_;
  std::size_t admitted_without_token_ = 0;
};

}  // namespace avspeech
