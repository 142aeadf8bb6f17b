#pragma once
// Plays through a PortAudio output device. DAC times come from PortAudio's own
// outputBufferDacTime, mapped onto the steady clock inside the callback.
#include <memory>
#include <string>
#include <vector>

#include "server/audio/audio_sink.hpp"

namespace avspeech {

struct PortAudioCallback;

// RAII for Pa_Initialize / Pa_Terminate (reference counted by PortAudio itself).
class PortAudioSystem {
 public:
  PortAudioSystem();  // throws if PortAudio cannot initialise
  ~PortAudioSystem();
  PortAudioSystem(const PortAudioSystem&) = delete;
  PortAudioSystem& operator=(const PortAudioSystem&) = delete;

  struct Device {
    int index;
    std::string name;
    std::string host_api;
    int max_output_channels;
    double default_sample_rate;
    bool is_default;
  };
  std::vector<Device> output_devices() const;
};

class PortAudioSink final : public AudioSink {
 public:
  struct Options {
    int sample_rate = 22050;
    std::string device;        // a device name (or a unique part of it); empty = the default output
    double latency_s = 0.0;    // suggested output latency; 0 = the device's default low latency
  };

  // Throws std::runtime_error with the reason when no such device exists or it cannot open.
  explicit PortAudioSink(Options options);
  ~PortAudioSink() override;

  std::string description() const override { return description_; }
  // The output latency PortAudio reports for the open stream.
  double reported_latency_s() const { return latency_s_; }

 private:
  friend struct PortAudioCallback;
  // Runs on PortAudio's real-time thread.
  void on_buffer(std::int16_t* out, unsigned long frames, double dac_ahead_s);

  PortAudioSystem system_;
  void* stream_ = nullptr;
  std::string description_;
  double latency_s_ = 0;
};

}  // namespace avspeech
