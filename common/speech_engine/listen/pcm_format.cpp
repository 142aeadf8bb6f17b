#include "common/speech_engine/listen/pcm_format.hpp"

#include <charconv>
#include <stdexcept>

namespace avspeech {

std::optional<std::string> pcm_format_problem(const PcmFormat& format) {
  // Below 8 kHz speech loses the fricatives' hiss that the lips are read from; above 192 kHz no
  // capture device or file format in use delivers it, so such a rate is a client's mistake.
  if (format.sample_rate < PcmLimits::kMinRate || format.sample_rate > PcmLimits::kMaxRate)
    return "the sample rate is " + std::to_string(format.sample_rate) + " Hz; it must be " +
           std::to_string(PcmLimits::kMinRate) + ".." + std::to_string(PcmLimits::kMaxRate);
  // Channels are mixed to one voice; eight covers 7.1 captures.
  if (format.channels < 1 || format.channels > PcmLimits::kMaxChannels)
    return "the audio has " + std::to_string(format.channels) + " channels; it must have 1.." +
           std::to_string(PcmLimits::kMaxChannels);
  return std::nullopt;
}

std::string_view encoding_name(PcmFormat::Encoding encoding) {
  return encoding == PcmFormat::Encoding::f32le ? "f32le" : "s16le";
}

std::optional<PcmFormat::Encoding> encoding_from_name(std::string_view name) {
  if (name == "s16le") return PcmFormat::Encoding::s16le;
  if (name == "f32le") return PcmFormat::Encoding::f32le;
  return std::nullopt;
}

PcmFormat parse_pcm_format(std::string_view text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("audio format \"" + std::string(text) + "\": " + why +
                                 " (RATE[:CHANNELS[:s16le|f32le]], e.g. 16000 or 48000:2:f32le)");
  };
  PcmFormat format;
  std::string_view rest = text;
  const auto field = [&]() {
    const std::size_t colon = rest.find(':');
    const std::string_view f = rest.substr(0, colon);
    rest = colon == std::string_view::npos ? std::string_view{} : rest.substr(colon + 1);
    return f;
  };
  const auto number = [&](std::string_view f, int& out) {
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), out);
    if (ec != std::errc{} || end != f.data() + f.size()) throw bad("\"" + std::string(f) + "\" is not a number");
  };
  number(field(), format.sample_rate);
  if (!rest.empty()) number(field(), format.channels);
  if (!rest.empty()) {
    const std::string_view name = field();
    const auto encoding = encoding_from_name(name);
    if (!encoding) throw bad("unknown encoding \"" + std::string(name) + "\"");
    format.encoding = *encoding;
  }
  if (!rest.empty()) throw bad("too many fields");
  if (auto problem = pcm_format_problem(format)) throw bad(*problem);
  return format;
}

}  // namespace avspeech
