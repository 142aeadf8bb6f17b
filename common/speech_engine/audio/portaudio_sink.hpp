#pragma once
// Plays through a PortAudio output device. DAC times come from PortAudio's own
// outputBufferDacTime, mapped onto the steady clock inside the callback.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "common/speech_engine/audio/audio_sink.hpp"
#include "common/speech_engine/audio/portaudio_system.hpp"

namespace avspeech {

struct PortAudioCallback;

class PortAudioSink final : public AudioSink {
 public:
  struct Options {
    int sample_rate = 22050;
    std::string device;        // a device name (or a unique part of it); empty = the default output
    // Suggested output latency; 0 = the device's default *high* latency, which PortAudio
    // meant for robust non-interactive playback. The clock maps DAC times, so latency does
    // not cost sync; through ALSA's pulse plugin the default low latency (8.7 ms, 64-frame
    // buffers) underruns on a loaded machine, and every underrun is a glitch and a jump.
    double latency_s = 0.0;
  };

  // Throws std::runtime_error with the reason when no such device exists or it cannot open.
  explicit PortAudioSink(Options options);
  ~PortAudioSink() override;

  std::string description() const override { return description_; }
  // The output latency PortAudio reports for the open stream.
  double reported_latency_s() const { return latency_s_; }
  // How long after the stream started the device was seen playing in real time, and
  // whether it was (false: the warm-up gave up and the renderer runs anyway).
  double warmup_s() const { return warmup_s_; }
  bool steady_at_start() const { return steady_at_start_; }
  // Since the warm-up: how often a buffer's DAC time was off (by more than 2 ms) from
  // where the previous buffer's DAC time and length put it, and the largest such jump.
  // Each one means the device stalled (or skipped): the audio path was starved.
  std::uint64_t timing_jumps() const { return jumps_.load(std::memory_order_relaxed); }
  double largest_timing_jump_s() const {
    return static_cast<double>(largest_jump_ns_.load(std::memory_order_relaxed)) * 1e-9;
  }

 private:
  friend struct PortAudioCallback;
  // Runs on PortAudio's real-time thread.
  void on_buffer(std::int16_t* out, unsigned long frames, double dac_ahead_s);

  PortAudioSystem system_;
  void* stream_ = nullptr;
  std::string description_;
  double latency_s_ = 0;
  double warmup_s_ = 0;
  bool steady_at_start_ = false;

  // Warm-up: PortAudio fills the device buffer before the device runs, and a sound server
  // may take a while (up to seconds: a suspended or timer-driven sink) to start consuming,
  // so the DAC times of those first buffers are wrong. Until the DAC times of successive
  // buffers agree with the frames between them over a stretch of real time, the callback
  // plays silence and the renderer (hence the clock) does not see the device at all.
  std::atomic<bool> playing_{false};
  std::atomic<bool> called_back_{false};
  std::atomic<std::int64_t> playing_since_ns_{0};
  // Owned by the callback.
  std::int64_t first_callback_ns_ = 0;
  std::int64_t window_start_ns_ = 0;   // server time of the window's first callback
  std::int64_t window_dac_ns_ = 0;     // DAC time of the window's first frame
  std::int64_t window_frames_ = 0;     // frames delivered in the window before this buffer
  std::int64_t expected_dac_ns_ = 0;   // where the next buffer's DAC time should be
  std::atomic<std::uint64_t> jumps_{0};
  std::atomic<std::int64_t> largest_jump_ns_{0};
};

}  // namespace avspeech
