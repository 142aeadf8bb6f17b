#pragma once
// The audio sink interface. Every sink plays through an AudioRenderer (the callback's code)
// and keeps an AudioClock; implementations differ only in what drives the renderer: a
// PortAudio device, a virtual device paced by the steady clock, or a WAV file.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "common/speech_engine/audio/audio_clock.hpp"
#include "common/speech_engine/audio/audio_renderer.hpp"

namespace avspeech {

class AudioSink {
 public:
  virtual ~AudioSink() = default;
  AudioSink(const AudioSink&) = delete;
  AudioSink& operator=(const AudioSink&) = delete;

  virtual std::string description() const = 0;
  int sample_rate() const { return renderer_.sample_rate(); }

  // Writer side: one thread at a time. write() never blocks; it takes what fits.
  // `not_before`: a scheduled start (see AudioRenderer::begin_utterance), as a DAC time:
  // the extra output latency (AudioClock) not included.
  bool begin_utterance(UtteranceId id, std::optional<ServerTime> not_before = std::nullopt) {
    return renderer_.begin_utterance(id, not_before ? to_ns(*not_before) : 0);
  }
  virtual std::size_t write(std::span<const std::int16_t> samples) { return renderer_.write(samples); }
  bool end_utterance(UtteranceId id) { return renderer_.end_utterance(id); }

  // Any thread.
  void flush() { renderer_.flush(); }
  // Drops one utterance's samples and keeps the others' (AudioRenderer::discard). One thread.
  bool discard(UtteranceId id) { return renderer_.discard(id); }
  void set_paused(bool paused) { renderer_.set_paused(paused); }
  bool paused() const { return renderer_.paused(); }
  std::size_t queued() const { return renderer_.queued(); }

  // One thread polls the clock and reads it.
  AudioClock& clock() { return clock_; }

 protected:
  AudioSink(int sample_rate, std::size_t ring_samples) : renderer_(sample_rate, ring_samples),
                                                          clock_(renderer_, sample_rate) {}
  AudioRenderer& renderer() { return renderer_; }

 private:
  AudioRenderer renderer_;
  AudioClock clock_;
};

}  // namespace avspeech
