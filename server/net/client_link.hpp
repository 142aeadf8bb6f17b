#pragma once
// What the speech service sees of a connected client: a way to send it messages and to
// end the connection. Sessions implement it; tests can too.
//
// No method calls back into the ClientHandler before it returns: a send that overflows the
// client's queue, or a close, ends the connection later (on_disconnect comes by post), so a
// handler may send to its clients while it walks its list of them.
#include <cstdint>
#include <string>

#include "avspeech/v1/protocol.pb.h"
#include "server/net/encoded_message.hpp"

namespace avspeech {

class ClientLink {
 public:
  virtual ~ClientLink() = default;
  virtual std::uint64_t link_id() const = 0;
  virtual std::string peer() const = 0;     // address:port, for the log
  virtual std::string address() const = 0;  // the peer's address alone (what per-address limits count)
  virtual bool is_loopback() const = 0;
  // Queues a message behind what is already queued. Never blocks; a client that does not
  // read is disconnected once its queue passes its bound.
  virtual void send(const v1::Envelope& message) = 0;
  // The same for a message sent to many clients, encoded once.
  virtual void send(const EncodedMessage& message) = 0;
  // Queues a message that does not count against the queue's bound: a joiner's catch-up,
  // which may be larger than the bound and must reach it whole.
  virtual void send_uncounted(const v1::Envelope& message) = 0;
  // The client's hello was accepted: it may now send larger messages and exchange clocks,
  // and its hello deadline no longer applies.
  virtual void admit() = 0;
  // Sends what is queued, then closes (within a short deadline, even if the peer does not read).
  virtual void close_after_flush() = 0;
};

// The receiver of a session's messages (the speech service).
class ClientHandler {
 public:
  virtual ~ClientHandler() = default;
  virtual void on_message(ClientLink& link, const v1::Envelope& message) = 0;
  virtual void on_disconnect(ClientLink& link) = 0;
};

// An Error for `link` (with the id of the request it answers, 0 for none): how every part
// of the server refuses something.
inline void send_error(ClientLink& link, v1::ErrorCode code, const std::string& message, std::uint64_t request_id = 0) {
  v1::Envelope e;
  e.mutable_error()->set_code(code);
  e.mutable_error()->set_message(message);
  e.mutable_error()->set_request_id(request_id);
  link.send(e);
}

}  // namespace avspeech
