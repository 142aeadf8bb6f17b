#include "server/net/connection_registry.hpp"

namespace avspeech {

ConnectionRegistry::ConnectionRegistry(ClientHandler& service, Logger& log, ConnectionLimits limits)
    : service_(service), log_(log), limits_(limits) {}

bool ConnectionRegistry::add(std::shared_ptr<ManagedConnection> connection) {
  ClientLink& link = connection->link();
  const bool full = connections_.size() >= limits_.max_sockets;
  if (full && unauthenticated_.empty()) {
    log_.peer("accept", LogLevel::warning,
              "refusing " + link.peer() + ": " + std::to_string(connections_.size()) + " connections open, the limit");
    return false;
  }
  if (full || unauthenticated_.size() >= limits_.max_unauthenticated)
    close_oldest_unauthenticated("the oldest of " + std::to_string(unauthenticated_.size()) +
                                 " connections without a hello");
  unauthenticated_.emplace(link.link_id(), connection.get());
  connections_.emplace(link.link_id(), std::move(connection));
  log_.peer(link.address(), LogLevel::debug, "connection from " + link.peer());
  return true;
}

void ConnectionRegistry::close_oldest_unauthenticated(const std::string& why) {
  const auto oldest = unauthenticated_.begin();
  log_.peer("accept", LogLevel::info, "closing " + oldest->second->link().peer() + ": " + why);
  oldest->second->close();
  unauthenticated_.erase(oldest);
}

bool ConnectionRegistry::free_one() {
  if (unauthenticated_.empty()) return false;
  close_oldest_unauthenticated("out of descriptors");
  return true;
}

void ConnectionRegistry::close_all() {
  for (auto& [id, connection] : connections_) connection->close_after_flush();  // closes later, never from here
}

void ConnectionRegistry::on_message(ClientLink& link, const v1::Envelope& message) {
  service_.on_message(link, message);
  const auto it = unauthenticated_.find(link.link_id());
  if (it != unauthenticated_.end() && it->second->admitted()) unauthenticated_.erase(it);
}

void ConnectionRegistry::on_disconnect(ClientLink& link) {
  unauthenticated_.erase(link.link_id());
  auto it = connections_.find(link.link_id());
  if (it == connections_.end()) return;  // a refused connection
  auto keep = it->second;                // the session outlives this call
  connections_.erase(it);
  service_.on_disconnect(link);
}

}  // namespace avspeech
