#include "common/speech_engine/listen/wav_reader.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace avspeech {
namespace {

constexpr std::uint16_t kFormatPcm = 1;
constexpr std::uint16_t kFormatFloat = 3;
constexpr std::uint16_t kFormatExtensible = 0xFFFE;

std::uint32_t u32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
std::uint16_t u16(const unsigned char* p) { return static_cast<std::uint16_t>(p[0] | p[1] << 8); }

void read_exactly(std::istream& in, unsigned char* out, std::size_t n, const char* what) {
  in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
  if (static_cast<std::size_t>(in.gcount()) != n) throw std::runtime_error(std::string("WAV: truncated ") + what);
}

}  // namespace

WavHeader read_wav_header(std::istream& in) {
  std::array<unsigned char, 12> riff{};
  read_exactly(in, riff.data(), riff.size(), "header");
  if (std::string(riff.begin(), riff.begin() + 4) != "RIFF" || std::string(riff.begin() + 8, riff.end()) != "WAVE")
    throw std::runtime_error("not a WAV file (no RIFF/WAVE header)");
  std::optional<PcmFormat> format;
  // Chunks before "data" (fmt, LIST, fact...) are read or skipped; a reader of a pipe cannot seek.
  for (int chunks = 0; chunks < 64; ++chunks) {
    std::array<unsigned char, 8> head{};
    read_exactly(in, head.data(), head.size(), "chunk header");
    const std::string id(head.begin(), head.begin() + 4);
    const std::uint32_t size = u32(head.data() + 4);
    if (id == "data") {
      if (!format) throw std::runtime_error("WAV: the samples come before their format (no fmt chunk)");
      WavHeader header{*format, std::nullopt};
      if (size != 0 && size != 0xFFFFFFFFu) header.data_bytes = size;
      return header;
    }
    if (id == "fmt ") {
      if (size < 16 || size > 64) throw std::runtime_error("WAV: a fmt chunk of " + std::to_string(size) + " bytes");
      std::array<unsigned char, 64> fmt{};
      read_exactly(in, fmt.data(), size + (size & 1), "fmt chunk");
      std::uint16_t tag = u16(fmt.data());
      const std::uint16_t bits = u16(fmt.data() + 14);
      if (tag == kFormatExtensible && size >= 26) tag = u16(fmt.data() + 24);  // the sub-format GUID's first two bytes
      PcmFormat f;
      f.channels = u16(fmt.data() + 2);
      f.sample_rate = static_cast<int>(u32(fmt.data() + 4));
      if (tag == kFormatPcm && bits == 16) f.encoding = PcmFormat::Encoding::s16le;
      else if (tag == kFormatFloat && bits == 32) f.encoding = PcmFormat::Encoding::f32le;
      else
        throw std::runtime_error("WAV: format " + std::to_string(tag) + " with " + std::to_string(bits) +
                                 " bits; avspeech takes 16-bit PCM or 32-bit float");
      if (auto problem = pcm_format_problem(f)) throw std::runtime_error("WAV: " + *problem);
      format = f;
      continue;
    }
    in.ignore(static_cast<std::streamsize>(size) + (size & 1));
    if (!in) throw std::runtime_error("WAV: truncated " + id + " chunk");
  }
  throw std::runtime_error("WAV: no data chunk among the first 64");
}

}  // namespace avspeech
