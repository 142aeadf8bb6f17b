#pragma once
// One message for many clients: framed once per wire format, on first use, and shared, so a
// broadcast to a thousand displays serializes it once (or twice, if some speak JSON).
#include <optional>
#include <string>

#include "avspeech/v1/protocol.pb.h"
#include "common/framing.hpp"

namespace avspeech {

class EncodedMessage {
 public:
  explicit EncodedMessage(const v1::Envelope& message) : message_(message) {}

  const std::string& frame(WireFormat format) const {
    auto& cached = format == WireFormat::json ? json_ : binary_;
    if (!cached) cached = encode_frame(message_, format);
    return *cached;
  }

 private:
  const v1::Envelope& message_;
  mutable std::optional<std::string> binary_, json_;
};

}  // namespace avspeech
