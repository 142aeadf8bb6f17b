#include "server/service/clients.hpp"

namespace avspeech {

ServiceClient& Clients::of(ClientLink& link) {
  ServiceClient fresh;
  fresh.link = &link;
  return clients_.try_emplace(link.link_id(), fresh).first->second;
}

void Clients::admit(ServiceClient& client, v1::Role role, std::string name) {
  client.role = role;
  client.name = std::move(name);
  if (!client.holds_token) ++admitted_without_token_;
}

void Clients::remove(std::uint64_t link_id) {
  const auto it = clients_.find(link_id);
  if (it == clients_.end()) return;
  if (it->second.admitted() && !it->second.holds_token) --admitted_without_token_;
  clients_.erase(it);
}

const ServiceClient* Clients::find(std::uint64_t link_id) const {
  const auto it = clients_.find(link_id);
  return it == clients_.end() ? nullptr : &it->second;
}

void Clients::broadcast_to_displays(const v1::Envelope& message) {
  const EncodedMessage encoded(message);
  for (auto& [id, client] : clients_)
    if (client.role == v1::ROLE_DISPLAY) client.link->send(encoded);
}

void Clients::send_to_controls(const v1::Envelope& message, const std::function<bool(const ServiceClient&)>& wants) {
  for (auto& [id, client] : clients_)
    if (client.role == v1::ROLE_CONTROL && wants(client)) client.link->send(message);
}

}  // namespace avspeech
