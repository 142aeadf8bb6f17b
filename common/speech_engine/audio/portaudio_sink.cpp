#include "common/speech_engine/audio/portaudio_sink.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include <portaudio.h>

namespace avspeech {
namespace {

// Warm-up (see portaudio_sink.hpp): the device counts as playing once the DAC times of its
// buffers have followed the frames delivered, within kSteadyToleranceNs, for kSteadyNs of
// real time; the warm-up gives up after kWarmupLimitNs and lets the renderer run anyway.
constexpr std::int64_t kSteadyNs = 100'000'000;
constexpr std::int64_t kSteadyToleranceNs = 5'000'000;
constexpr std::int64_t kWarmupLimitNs = 3'000'000'000;
// Once playing, a buffer whose DAC time is this far from where the previous buffer put it
// counts as a timing jump. Through ALSA's pulse plugin successive buffers agree within
// 0.1 ms typically and 0.8 ms at worst while nothing stalls.
constexpr std::int64_t kBufferJumpNs = 2'000'000;

}  // namespace

struct PortAudioCallback {
  static int run(const void*, void* output, unsigned long frames, const PaStreamCallbackTimeInfo* time,
                 PaStreamCallbackFlags, void* self) {
    auto& sink = *static_cast<PortAudioSink*>(self);
    const double ahead_s =
        time && time->outputBufferDacTime > 0 ? time->outputBufferDacTime - time->currentTime : sink.latency_s_;
    sink.on_buffer(static_cast<std::int16_t*>(output), frames, ahead_s);
    return paContinue;
  }
};


PortAudioSink::PortAudioSink(Options options) : AudioSink(options.sample_rate, 1 << 16) {
  const auto found = system_.find(PortAudioSystem::Direction::output, options.device);
  if (!found)
    throw std::runtime_error(options.device.empty() ? "PortAudio has no default output device"
                                                    : "no PortAudio output device named \"" + options.device + "\"");
  const PaDeviceIndex device = found->index;
  const PaDeviceInfo* info = Pa_GetDeviceInfo(device);
  PaStreamParameters parameters{};
  parameters.device = device;
  parameters.channelCount = 1;
  parameters.sampleFormat = paInt16;
  parameters.suggestedLatency = options.latency_s > 0 ? options.latency_s : info->defaultHighOutputLatency;
  PaStream* stream = nullptr;
  PaError e;
  {
    QuietStderr quiet;
    e = Pa_OpenStream(&stream, nullptr, &parameters, options.sample_rate, paFramesPerBufferUnspecified,
                      paNoFlag, &PortAudioCallback::run, this);
  }
  if (e != paNoError)
    throw std::runtime_error(std::string("cannot open PortAudio device \"") + info->name + "\": " + Pa_GetErrorText(e));
  stream_ = stream;
  if (const PaStreamInfo* si = Pa_GetStreamInfo(stream)) latency_s_ = si->outputLatency;

  const std::int64_t start_ns = to_ns(server_now());
  if ((e = Pa_StartStream(stream)) != paNoError) {
    Pa_CloseStream(stream);
    stream_ = nullptr;
    throw std::runtime_error(std::string("cannot start PortAudio device \"") + info->name + "\": " + Pa_GetErrorText(e));
  }
  // Wait for the warm-up, so that a device that opens but never plays is an error here
  // (the caller can fall back to another sink) rather than silence later.
  const auto give_up = server_now() + std::chrono::nanoseconds(kWarmupLimitNs + 1'000'000'000);
  while (!playing_.load(std::memory_order_acquire) && server_now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  if (!playing_.load(std::memory_order_acquire)) {
    const bool called = called_back_.load(std::memory_order_acquire);
    Pa_StopStream(stream);
    Pa_CloseStream(stream);
    stream_ = nullptr;
    throw std::runtime_error(std::string("PortAudio device \"") + info->name + "\" opened but " +
                             (called ? "does not start playing" : "never asks for audio"));
  }
  warmup_s_ = static_cast<double>(playing_since_ns_.load(std::memory_order_acquire) - start_ns) * 1e-9;
  const PaHostApiInfo* api = Pa_GetHostApiInfo(info->hostApi);
  description_ = std::string("PortAudio device \"") + info->name + "\" (" + (api ? api->name : "?") + ", " +
                 std::to_string(options.sample_rate) + " Hz, output latency " +
                 std::to_string(static_cast<int>(std::lround(latency_s_ * 1000))) + " ms, playing " +
                 std::to_string(static_cast<int>(std::lround(warmup_s_ * 1000))) + " ms after start" +
                 (steady_at_start_ ? "" : ", timing unsteady") + ")";
}

PortAudioSink::~PortAudioSink() {
  if (!stream_) return;
  Pa_StopStream(static_cast<PaStream*>(stream_));
  Pa_CloseStream(static_cast<PaStream*>(stream_));
}

void PortAudioSink::on_buffer(std::int16_t* out, unsigned long frames, double dac_ahead_s) {
  // PortAudio's times share the stream's own clock; the distance from "now" to the DAC
  // time is what carries over, so it is added to the steady clock read right here.
  const std::int64_t now_ns = to_ns(server_now());
  const std::int64_t dac_ns = now_ns + std::llround(std::max(dac_ahead_s, 0.0) * 1e9);
  if (!playing_.load(std::memory_order_relaxed)) {
    if (!called_back_.load(std::memory_order_relaxed)) {
      first_callback_ns_ = now_ns;
      window_start_ns_ = now_ns;
      window_dac_ns_ = dac_ns;
      window_frames_ = 0;
      called_back_.store(true, std::memory_order_release);
    }
    const std::int64_t expected_ns =
        window_dac_ns_ + std::llround(static_cast<double>(window_frames_) * 1e9 / sample_rate());
    if (std::llabs(dac_ns - expected_ns) > kSteadyToleranceNs) {
      // The device stalled (or jumped): its earlier DAC times were wrong. Start over here.
      window_start_ns_ = now_ns;
      window_dac_ns_ = dac_ns;
      window_frames_ = 0;
    }
    const bool steady = now_ns - window_start_ns_ >= kSteadyNs;
    if (!steady && now_ns - first_callback_ns_ < kWarmupLimitNs) {
      window_frames_ += static_cast<std::int64_t>(frames);
      std::fill(out, out + frames, std::int16_t{0});
      return;
    }
    steady_at_start_ = steady;
    playing_since_ns_.store(now_ns, std::memory_order_relaxed);
    playing_.store(true, std::memory_order_release);
  } else if (const std::int64_t jump = std::llabs(dac_ns - expected_dac_ns_); jump > kBufferJumpNs) {
    jumps_.fetch_add(1, std::memory_order_relaxed);
    if (jump > largest_jump_ns_.load(std::memory_order_relaxed)) largest_jump_ns_.store(jump, std::memory_order_relaxed);
  }
  expected_dac_ns_ = dac_ns + std::llround(static_cast<double>(frames) * 1e9 / sample_rate());
  renderer().render(std::span(out, frames), dac_ns, 1e9 / sample_rate());
}

}  // namespace avspeech
