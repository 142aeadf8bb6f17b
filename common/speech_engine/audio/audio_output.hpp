#pragma once
// Chooses and opens the audio sink from options: a PortAudio device when one works, else
// the virtual sink, said plainly in the log.
#include <filesystem>
#include <memory>
#include <string>

#include "common/log.hpp"
#include "common/speech_engine/audio/audio_sink.hpp"

namespace avspeech {

struct AudioOutputOptions {
  std::string output = "auto";          // auto | portaudio | virtual
  std::string device;                   // PortAudio device name; empty = default
  double device_latency_ms = 0;         // suggested PortAudio latency; 0 = device default
  double virtual_latency_ms = 50;       // output latency of the virtual sink
  double virtual_drift_ppm = 0;         // clock drift of the virtual sink
  bool keep_record = false;             // virtual sink: keep its truth record
};

std::unique_ptr<AudioSink> open_audio_output(const AudioOutputOptions& options, int sample_rate, Logger& log);

}  // namespace avspeech
