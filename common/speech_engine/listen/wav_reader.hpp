#pragma once
// Reads the header of a WAV file (RIFF, PCM 16-bit or IEEE float 32-bit, any rate and channel
// count) up to its samples, so that they can be sent on as they are read, from a file or a pipe.
#include <cstdint>
#include <istream>
#include <optional>

#include "common/speech_engine/listen/pcm_format.hpp"

namespace avspeech {

struct WavHeader {
  PcmFormat format;
  // Bytes of samples that follow; nothing when the header does not say (a pipe's writer that
  // could not seek back writes 0 or 0xFFFFFFFF): read to the end.
  std::optional<std::uint64_t> data_bytes;
};

// Leaves `in` at the first sample. Throws std::runtime_error saying what is wrong (not RIFF,
// truncated, a compressed or 24-bit encoding, a format the server does not take).
WavHeader read_wav_header(std::istream& in);

}  // namespace avspeech
