#pragma once
// One message for many clients: framed once per wire format, on first use, and shared, so a
// broadcast to a thousand displays serializes it once (or twice, if some speak JSON) and
// their send queues hold one copy of it between them.
#include <memory>
#include <string>

#include "avspeech/v1/protocol.pb.h"
#include "common/framing.hpp"

namespace avspeech {

using SharedFrame = std::shared_ptr<const std::string>;

class EncodedMessage {
 public:
  explicit EncodedMessage(const v1::Envelope& message) : message_(message) {}

  // Framed for a byte stream (TCP): length-prefixed protobuf, or a JSON line.
  const SharedFrame& frame(WireFormat format) const {
    auto& cached = format == WireFormat::json ? json_ : binary_;
    if (!cached) cached = std::make_shared<const std::string>(encode_frame(message_, format));
    return cached;
  }
  // Unframed, for transports of whole messages (WebSocket).
  const SharedFrame& message(WireFormat format) const {
    auto& cached = format == WireFormat::json ? json_message_ : binary_message_;
    if (!cached) cached = std::make_shared<const std::string>(encode_message(message_, format));
    return cached;
  }

 private:
  const v1::Envelope& message_;
  mutable SharedFrame binary_, json_, binary_message_, json_message_;
};

}  // namespace avspeech
