// The frame decoder on arbitrary bytes, fed in pieces whose sizes the input chooses: every
// result must be one of the four kinds, a fatal error must stay fatal, and what is buffered
// never exceeds the limit by more than one read.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "common/framing.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  constexpr std::size_t kLimit = 4096;
  avspeech::FrameDecoder decoder(kLimit);
  const std::size_t piece = 1 + data[0] % 64;  // the first byte sets how the rest is split
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  avspeech::v1::Envelope message;
  bool fatal = false;
  for (std::size_t at = 0; at < bytes.size(); at += piece) {
    decoder.feed(bytes.substr(at, piece));
    for (;;) {
      const auto r = decoder.next(message);
      using Kind = avspeech::FrameDecoder::Result::Kind;
      if (fatal && r.kind != Kind::fatal) std::abort();  // framing once lost is never found again
      if (r.kind == Kind::fatal) fatal = true;
      if (r.kind == Kind::need_more || r.kind == Kind::fatal) break;
      if (r.kind == Kind::bad_message && r.code == avspeech::v1::ERROR_INVALID_ARGUMENT && r.request_id == 0)
        std::abort();  // an invalid argument always names its request
    }
    if (!fatal && decoder.buffered() > kLimit + 16 + piece) std::abort();
  }
  return 0;
}
