#pragma once
// Turns a client's PCM (any rate, channel count and encoding the server takes) into what the
// engine plays: mono 16-bit samples at the engine's rate. Channels are averaged; the rate is
// converted by libsamplerate, whose output is aligned with its input (output sample n is the
// input's instant n / ratio), so the utterance's sample 0 is the first sample sent.
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "common/speech_engine/listen/pcm_format.hpp"

namespace avspeech {

// One libsamplerate converter, mono, float samples in and out.
class RateConverter {
 public:
  RateConverter(int from_rate, int to_rate);  // throws std::runtime_error when libsamplerate refuses
  ~RateConverter();
  RateConverter(const RateConverter&) = delete;
  RateConverter& operator=(const RateConverter&) = delete;

  // Appends the converted samples that `in` makes available; with `last`, also the converter's
  // tail (the input ended).
  void convert(std::span<const float> in, bool last, std::vector<float>& out);
  bool passthrough() const { return ratio_ == 1.0; }

 private:
  struct State;
  std::unique_ptr<State> state_;
  double ratio_;
};

class PcmDecoder {
 public:
  PcmDecoder(PcmFormat from, int to_rate);

  // `bytes` holds whole frames. Appends their samples, converted, to `out`.
  void decode(std::string_view bytes, std::vector<std::int16_t>& out);
  // The input ended: the converter's last samples.
  void finish(std::vector<std::int16_t>& out);

 private:
  void emit(std::span<const float> mono, bool last, std::vector<std::int16_t>& out);

  PcmFormat from_;
  RateConverter converter_;
  std::vector<float> mono_, converted_;
};

}  // namespace avspeech
