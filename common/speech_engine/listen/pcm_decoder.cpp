#include "common/speech_engine/listen/pcm_decoder.hpp"

#include <samplerate.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace avspeech {

struct RateConverter::State {
  SRC_STATE* converter = nullptr;
  ~State() {
    if (converter) src_delete(converter);
  }
};

RateConverter::RateConverter(int from_rate, int to_rate)
    : state_(std::make_unique<State>()), ratio_(static_cast<double>(to_rate) / from_rate) {
  if (passthrough()) return;
  int error = 0;
  // The fastest of libsamplerate's band-limited converters: flat to 80 % of the band with
  // 97 dB of rejection, ample for speech, at a few percent of a core for 48 kHz.
  state_->converter = src_new(SRC_SINC_FASTEST, 1, &error);
  if (!state_->converter) throw std::runtime_error(std::string("libsamplerate: ") + src_strerror(error));
}

RateConverter::~RateConverter() = default;

void RateConverter::convert(std::span<const float> in, bool last, std::vector<float>& out) {
  if (passthrough()) {
    out.insert(out.end(), in.begin(), in.end());
    return;
  }
  // Room for everything this input can give (plus the converter's tail at the end).
  std::vector<float> piece(static_cast<std::size_t>(std::ceil(static_cast<double>(in.size()) * ratio_)) + 4096);
  SRC_DATA data{};
  data.src_ratio = ratio_;
  data.end_of_input = last ? 1 : 0;
  std::size_t used = 0;
  for (;;) {
    data.data_in = in.data() + used;
    data.input_frames = static_cast<long>(in.size() - used);
    data.data_out = piece.data();
    data.output_frames = static_cast<long>(piece.size());
    if (const int error = src_process(state_->converter, &data))
      throw std::runtime_error(std::string("libsamplerate: ") + src_strerror(error));
    out.insert(out.end(), piece.begin(), piece.begin() + data.output_frames_gen);
    used += static_cast<std::size_t>(data.input_frames_used);
    // Done when the input is used up and (at the end) the converter has nothing more to give.
    if (used >= in.size() && (!last || data.output_frames_gen == 0)) return;
  }
}

PcmDecoder::PcmDecoder(PcmFormat from, int to_rate) : from_(from), converter_(from.sample_rate, to_rate) {}

void PcmDecoder::decode(std::string_view bytes, std::vector<std::int16_t>& out) {
  const std::size_t frame = from_.bytes_per_frame(), channels = static_cast<std::size_t>(from_.channels);
  const std::size_t frames = bytes.size() / frame;
  mono_.assign(frames, 0.0f);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  static_assert(std::endian::native == std::endian::little, "the wire's samples are little-endian, as this host");
  for (std::size_t i = 0; i < frames; ++i) {
    float sum = 0;
    for (std::size_t c = 0; c < channels; ++c) {
      const unsigned char* s = p + i * frame + c * (frame / channels);
      if (from_.encoding == PcmFormat::Encoding::s16le) {
        std::int16_t v;
        std::memcpy(&v, s, sizeof v);
        sum += static_cast<float>(v) / 32768.0f;
      } else {
        float v;
        std::memcpy(&v, s, sizeof v);
        sum += std::isfinite(v) ? v : 0.0f;  // a NaN or infinity is a broken sample: silence
      }
    }
    mono_[i] = sum / static_cast<float>(channels);
  }
  emit(mono_, false, out);
}

void PcmDecoder::finish(std::vector<std::int16_t>& out) { emit({}, true, out); }

void PcmDecoder::emit(std::span<const float> mono, bool last, std::vector<std::int16_t>& out) {
  converted_.clear();
  converter_.convert(mono, last, converted_);
  for (const float v : converted_)
    out.push_back(static_cast<std::int16_t>(std::lround(std::clamp(v, -1.0f, 32767.0f / 32768.0f) * 32768.0f)));
}

}  // namespace avspeech
