// The JSON-lines parser (protobuf's JSON mapping behind FrameDecoder's line framing, with the
// UTF-8 check and the request-id recovery): arbitrary lines after a '{' that selects JSON.
// A parsed message must serialise back to JSON that parses to the same message.
#include <cstdint>
#include <cstdlib>
#include <string>

#include <google/protobuf/util/json_util.h>

#include "common/framing.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  avspeech::FrameDecoder decoder(1 << 16);
  std::string input = "{\"";  // JSON framing, whatever the input starts with
  input.append(reinterpret_cast<const char*>(data), size);
  input += '\n';
  decoder.feed(input);
  avspeech::v1::Envelope message;
  for (;;) {
    const auto r = decoder.next(message);
    using Kind = avspeech::FrameDecoder::Result::Kind;
    if (r.kind == Kind::need_more || r.kind == Kind::fatal) break;
    if (r.kind != Kind::message) continue;
    std::string json;
    if (!google::protobuf::util::MessageToJsonString(message, &json).ok()) std::abort();
    avspeech::v1::Envelope again;
    if (!google::protobuf::util::JsonStringToMessage(json, &again).ok()) std::abort();
    if (again.SerializeAsString() != message.SerializeAsString()) std::abort();
  }
  return 0;
}
