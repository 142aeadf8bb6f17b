#pragma once
// The format of audio a client sends: its rate, channel count and sample encoding (interleaved,
// little-endian), as the protocol's AudioFormat states it.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace avspeech {

struct PcmFormat {
  enum class Encoding : std::uint8_t { s16le, f32le };
  int sample_rate = 0;
  int channels = 1;
  Encoding encoding = Encoding::s16le;

  std::size_t bytes_per_frame() const {
    return static_cast<std::size_t>(channels) * (encoding == Encoding::s16le ? 2 : 4);
  }
  friend bool operator==(const PcmFormat&, const PcmFormat&) = default;
};

// The rates and channel counts the server takes, and why (pcm_format.cpp).
struct PcmLimits {
  static constexpr int kMinRate = 8000;
  static constexpr int kMaxRate = 192000;
  static constexpr int kMaxChannels = 8;
};

// Why `format` cannot be taken, in words for the client; nothing when it can.
std::optional<std::string> pcm_format_problem(const PcmFormat& format);

// "s16le" / "f32le" and back.
std::string_view encoding_name(PcmFormat::Encoding encoding);
std::optional<PcmFormat::Encoding> encoding_from_name(std::string_view name);

// "16000" "22050:2" "48000:2:f32le": the CLI's --audio-format for raw PCM on a pipe. Throws
// std::invalid_argument with the reason.
PcmFormat parse_pcm_format(std::string_view text);

}  // namespace avspeech
