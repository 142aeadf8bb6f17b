#pragma once
// Records from a PortAudio input device (a microphone, a sound server's source or monitor):
// int16 frames in the device's channel layout, handed from the real-time callback to one reader
// through a lock-free ring. The callback only copies and counts; a reader that falls behind
// loses the newest audio, counted as an overrun, and never holds the callback up.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "common/speech_engine/audio/portaudio_system.hpp"
#include "common/speech_engine/audio/spsc_ring.hpp"
#include "common/time.hpp"

namespace avspeech {

struct PortAudioCaptureCallback;

class PortAudioCapture {
 public:
  struct Options {
    std::string device;      // a device name (or a unique part of it); empty = the default input
    int sample_rate = 16000;
    // Channels wanted; a device that cannot record this many is recorded with all of its own
    // (at most 8), interleaved.
    int channels = 1;
    // Suggested input latency; 0 = the device's default low latency. Unlike the output's, it
    // adds to the delay of live audio one for one.
    double latency_s = 0.0;
    double buffer_s = 2.0;  // the ring between the callback and the reader
  };

  // Throws std::runtime_error with the reason (naming the input devices there are) when no such
  // device exists or it cannot record at the rate.
  explicit PortAudioCapture(Options options);
  ~PortAudioCapture();
  PortAudioCapture(const PortAudioCapture&) = delete;
  PortAudioCapture& operator=(const PortAudioCapture&) = delete;

  std::string description() const { return description_; }
  int sample_rate() const { return sample_rate_; }
  int channels() const { return channels_; }
  // The input latency PortAudio reports for the open stream.
  double reported_latency_s() const { return latency_s_; }

  // Reader side (one thread). Moves up to out.size() samples (whole frames, interleaved) out of
  // the ring; returns how many.
  std::size_t read(std::span<std::int16_t> out);
  // Drops what the ring holds (audio from before the reader was ready).
  void discard_buffered();
  // Frames lost because the ring was full (the reader fell behind), and buffers in which the
  // device itself overflowed (the callback came too late for it).
  std::uint64_t frames_lost() const { return ring_overruns_.load(std::memory_order_relaxed); }
  std::uint64_t device_overflows() const { return device_overflows_.load(std::memory_order_relaxed); }
  // Recording frames count every frame the callback was given since the stream started, lost
  // ones included. The recording frame that the next read() starts with (exact while none are
  // lost; frames lost are counted as lost before it).
  std::uint64_t next_frame() const { return frames_taken_ + frames_lost(); }
  // When the device's ADC took recording frame `frame`, as PortAudio's input times say, dated
  // from the newest stamp the callback had left at the last read(); nothing before that. Only
  // as good as the host API's times: through ALSA's pulse plugin, a PulseAudio monitor's have
  // been seen to put the capture 700 ms earlier than it was.
  std::optional<ServerTime> captured_at(std::uint64_t frame) const;

 private:
  friend struct PortAudioCaptureCallback;
  // Runs on PortAudio's real-time thread.
  void on_buffer(const std::int16_t* in, unsigned long frames, double adc_ago_s, bool overflowed);

  struct Stamp {
    std::uint64_t frame = 0;   // recording frame of the buffer's first frame
    std::int64_t adc_ns = 0;   // when the ADC took it (server clock)
  };

  PortAudioSystem system_;
  void* stream_ = nullptr;
  std::string description_;
  int sample_rate_ = 0;
  int channels_ = 1;
  double latency_s_ = 0;
  std::unique_ptr<SpscRing<std::int16_t>> ring_;  // made once the channels are known
  SpscRing<Stamp> stamps_{64};
  std::atomic<std::uint64_t> ring_overruns_{0};  // frames
  std::atomic<std::uint64_t> device_overflows_{0};  // buffers PortAudio flagged
  // Owned by the callback.
  std::uint64_t frames_recorded_ = 0;
  // Owned by the reader: frames read or discarded.
  std::uint64_t frames_taken_ = 0;
  std::optional<Stamp> newest_stamp_;
};

}  // namespace avspeech
