#pragma once
// The protocol's vocabulary that both ends share (docs/protocol.md): its version and the
// sizes a client must be ready for.
#include <cstddef>
#include <cstdint>

namespace avspeech::protocol {

// Hello.protocol_version; the server refuses any other (section 12, compatibility rules).
inline constexpr std::uint32_t kVersion = 1;

// The largest message a client accepts from a server: a late joiner's timeline of the
// longest text the server takes (1 MiB of text, some 600,000 phonemes with their visemes)
// is well under this; anything larger means the stream is broken.
inline constexpr std::size_t kMaxServerMessageBytes = 64u << 20;

}  // namespace avspeech::protocol
