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
// One message without its framing (no length prefix, no newline): for transports that
// carry messages rather than a byte stream, such as WebSocket.
std::string encode_message(const google::protobuf::Message& message, WireFormat format);

class FrameDecoder {
 public:
  // The largest size protobuf can parse: 2 GiB - 1. Larger limits are refused.
  static constexpr std::size_t kMaxLimit = 0x7FFFFFFF;

  // Throws std::invalid_argument for a limit of 0 or over kMaxLimit.
  explicit FrameDecoder(std::size_t max_message_bytes);

  void feed(std::string_view bytes);
  // Changes the limit for the frames not yet begun (a server allows a peer larger frames
  // once it has said hello); same range as the constructor's.
  void set_max_message_bytes(std::size_t max_message_bytes);

  struct Result {
    enum class Kind {
      need_more,  // no complete frame buffered
      message,    // `out` holds the next message
      bad_message,  // one frame that did not parse; the stream goes on after it
      fatal,        // framing is lost (over-long frame, malformed length): close the connection
    };
    Kind kind = Kind::need_more;
    std::string error;
    // What the peer is told. bad_message: ERROR_INVALID_ARGUMENT when the frame is an
    // Envelope but for a text that is not UTF-8, with the id of the request it holds;
    // fatal: ERROR_TOO_LARGE for a frame over the limit; otherwise ERROR_BAD_MESSAGE and 0.
    v1::ErrorCode code = v1::ERROR_BAD_MESSAGE;
    std::uint64_t request_id = 0;
  };
  Result next(v1::Envelope& out);
  // One whole message, as next() parses a frame's body: protobuf wire format or one JSON
  // text. Never `fatal` or `need_more`.
  static Result parse(std::string_view message, WireFormat format, v1::Envelope& out);

  std::optional<WireFormat> format() const { return format_; }
  std::size_t buffered() const { return buffer_.size() - consumed_; }

 private:
  static Result too_large(std::string error);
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
