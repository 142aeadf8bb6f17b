#pragma once
// Every client connection of the server, TCP and WebSocket alike, counted against the same
// limits: peers that have not said hello yet are counted apart (a newcomer pushes out the
// oldest of them, so idle sockets can never keep a real client out) and there is a ceiling
// on connections of any kind. It stands between the sessions and the speech service,
// passing messages on and noting who has been admitted.
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "common/log.hpp"
#include "server/net/client_link.hpp"

namespace avspeech {

struct ConnectionLimits {
  std::size_t max_unauthenticated = 64;  // connections without an accepted hello
  std::size_t max_sockets = 4096 + 64 + 16;  // all connections: past it new ones are closed at once
  std::chrono::milliseconds accept_backoff{100};  // after an accept failure (out of descriptors)
};

// What the registry needs of a session besides its ClientLink side.
class ManagedConnection {
 public:
  virtual ~ManagedConnection() = default;
  virtual ClientLink& link() = 0;
  virtual bool admitted() const = 0;
  // Closes now; the registry hears of it through on_disconnect, by post.
  virtual void close() = 0;
  virtual void close_after_flush() = 0;
};

class ConnectionRegistry final : public ClientHandler {
 public:
  ConnectionRegistry(ClientHandler& service, Logger& log, ConnectionLimits limits);

  // Ids are unique across every kind of connection.
  std::uint64_t next_id() { return next_id_++; }
  // Takes a new connection, making room by closing the oldest unauthenticated one if need
  // be; false when it must be refused (every connection is a client: the ceiling is reached).
  bool add(std::shared_ptr<ManagedConnection> connection);
  // Out of descriptors: closes the oldest unauthenticated connection; false if there was none.
  bool free_one();
  void close_all();  // each after flushing, never from inside this call
  std::size_t size() const { return connections_.size(); }
  const ConnectionLimits& limits() const { return limits_; }

  void on_message(ClientLink& link, const v1::Envelope& message) override;
  void on_disconnect(ClientLink& link) override;

 private:
  void close_oldest_unauthenticated(const std::string& why);

  ClientHandler& service_;
  Logger& log_;
  ConnectionLimits limits_;
  std::map<std::uint64_t, std::shared_ptr<ManagedConnection>> connections_;
  std::map<std::uint64_t, ManagedConnection*> unauthenticated_;  // by id, so the oldest first
  std::uint64_t next_id_ = 1;
};

}  // namespace avspeech
