#include "common/speech_engine/audio/audio_output.hpp"

#include <stdexcept>

#include "common/speech_engine/audio/portaudio_sink.hpp"
#include "common/speech_engine/audio/virtual_sink.hpp"

namespace avspeech {
namespace {

std::unique_ptr<AudioSink> open_virtual(const AudioOutputOptions& options, int sample_rate) {
  VirtualSink::Options v;
  v.sample_rate = sample_rate;
  v.latency = std::chrono::duration_cast<Nanoseconds>(std::chrono::duration<double, std::milli>(options.virtual_latency_ms));
  v.drift_ppm = options.virtual_drift_ppm;
  v.keep_record = options.keep_record;
  return std::make_unique<VirtualSink>(v);
}

}  // namespace

std::unique_ptr<AudioSink> open_audio_output(const AudioOutputOptions& options, int sample_rate, Logger& log) {
  if (options.output == "virtual") {
    auto sink = open_virtual(options, sample_rate);
    log.info("audio output: " + sink->description());
    return sink;
  }
  if (options.output != "auto" && options.output != "portaudio")
    throw std::invalid_argument("unknown audio output \"" + options.output + "\" (use auto, portaudio or virtual)");
  try {
    auto sink = std::make_unique<PortAudioSink>(
        PortAudioSink::Options{sample_rate, options.device, options.device_latency_ms / 1000.0});
    log.info("audio output: " + sink->description());
    return sink;
  } catch (const std::exception& e) {
    if (options.output == "portaudio") throw;
    auto sink = open_virtual(options, sample_rate);
    log.warn(std::string("no usable audio device (") + e.what() + "); playing into the " + sink->description() +
             " instead: nothing will be heard");
    return sink;
  }
}

}  // namespace avspeech
