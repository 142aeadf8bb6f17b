#pragma once
// What the speech service sees of a connected client: a way to send it messages and to
// end the connection. Sessions implement it; tests can too.
#include <cstdint>
#include <string>

#include "avspeech/v1/protocol.pb.h"
#include "server/net/encoded_message.hpp"

namespace avspeech {

class ClientLink {
 public:
  virtual ~ClientLink() = default;
  virtual std::uint64_t link_id() const = 0;
  virtual std::string peer() const = 0;
  virtual bool is_loopback() const = 0;
  // Queues a message behind what is already queued. Never blocks; a client that does not
  // read is disconnected once its queue passes its bound.
  virtual void send(const v1::Envelope& message) = 0;
  // The same for a message sent to many clients, encoded once.
  virtual void send(const EncodedMessage& message) = 0;
  // Sends what is queued, then closes.
  virtual void close_after_flush() = 0;
};

// The receiver of a session's messages (the speech service).
class ClientHandler {
 public:
  virtual ~ClientHandler() = default;
  virtual void on_message(ClientLink& link, const v1::Envelope& message) = 0;
  virtual void on_disconnect(ClientLink& link) = 0;
};

}  // namespace avspeech
