#pragma once
// The protocol's vocabulary that both ends share (docs/protocol.md): its version, the sizes
// a client must be ready for, and the fixed limits of section 11.
#include <chrono>
#include <cstddef>
#include <cstdint>

namespace avspeech::protocol {

// Hello.protocol_version; the server refuses any other (section 12, compatibility rules).
inline constexpr std::uint32_t kVersion = 1;

// The largest message a client accepts from a server: a late joiner's timeline of the
// longest text the server takes (1 MiB of text, some 600,000 phonemes with their visemes)
// is well under this; anything larger means the stream is broken.
inline constexpr std::size_t kMaxServerMessageBytes = 64u << 20;

// A scheduled start (Speak/Calibrate.start_at_server_ns) holds the speech queue until it
// comes, so it may lie no further ahead than this.
inline constexpr std::chrono::hours kMaxScheduleAhead{1};

// The newest anchors a display gets when it joins. It needs the one in effect now and
// those already issued for the output latency ahead (a start, a stop, a pause may follow
// each other within it); periodic anchors come about once a second, so 8 is ample.
inline constexpr std::size_t kAnchorsForJoiners = 8;

}  // namespace avspeech::protocol
