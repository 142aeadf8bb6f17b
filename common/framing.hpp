#pragma once
// Framing of Envelope messages on a byte stream, in either of the protocol's two forms:
// varint-length-delimited protobuf, or one canonical-JSON message per line. A connection's
// form is chosen by its first byte ('{' = JSON). Sizes are checked before anything is
// buffered beyond the limit, so a hostile length prefix costs nothing.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "avspeech/v1/protocol.pb.h"

namespace avspeech {

enum class WireFormat { binary, json };

// Appends one framed message to `out`.
void append_frame(const google::protobuf::Message& message, WireFormat format, std::string& out);
std::string encode_frame(const google::protobuf::Message& message, WireFormat format);

class FrameDecoder {
 public:
  explicit FrameDecoder(std::size_t max_message_bytes);

  void feed(std::string_view bytes);

  struct Result {
    enum class Kind {
      need_more,  // no complete frame buffered
      message,    // `out` holds the next message
      bad_message,  // one frame that did not parse; the stream goes on after it
      fatal,        // framing is lost (over-long frame, malformed length): close the connection
    };
    Kind kind = Kind::need_more;
    std::string error;
  };
  Result next(v1::Envelope& out);

  std::optional<WireFormat> format() const { return format_; }
  std::size_t buffered() const { return buffer_.size() - consumed_; }

 private:
  Result next_binary(v1::Envelope& out);
  Result next_json(v1::Envelope& out);
  void compact();

  std::size_t max_message_bytes_;
  std::optional<WireFormat> format_;
  std::string buffer_;
  std::size_t consumed_ = 0;
  bool failed_ = false;
};

}  // namespace avspeech
