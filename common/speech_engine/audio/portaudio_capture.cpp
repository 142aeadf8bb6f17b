#include "common/speech_engine/audio/portaudio_capture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <portaudio.h>

namespace avspeech {
namespace {

constexpr int kMaxChannels = 8;  // what audio from elsewhere takes (AudioFormat.channels)

std::string input_device_names(const PortAudioSystem& system) {
  std::string names;
  for (const auto& d : system.input_devices()) names += (names.empty() ? "\"" : ", \"") + d.name + "\"";
  return names.empty() ? "PortAudio has no input devices here" : "PortAudio's input devices: " + names;
}

}  // namespace

struct PortAudioCaptureCallback {
  static int run(const void* input, void*, unsigned long frames, const PaStreamCallbackTimeInfo* time,
                 PaStreamCallbackFlags flags, void* self) {
    auto& capture = *static_cast<PortAudioCapture*>(self);
    // inputBufferAdcTime is on the stream's own clock: how long before "now" the buffer's first
    // frame was taken is what carries over to the steady clock.
    const double ago_s = time && time->inputBufferAdcTime > 0 ? time->currentTime - time->inputBufferAdcTime
                                                               : capture.latency_s_;
    capture.on_buffer(static_cast<const std::int16_t*>(input), frames, ago_s, (flags & paInputOverflow) != 0);
    return paContinue;
  }
};

PortAudioCapture::PortAudioCapture(Options options) {
  const auto device = system_.find(PortAudioSystem::Direction::input, options.device);
  if (!device)
    throw std::runtime_error((options.device.empty() ? std::string("PortAudio has no default input device")
                                                     : "no PortAudio input device named \"" + options.device + "\"") +
                             " (" + input_device_names(system_) + ")");
  const PaDeviceInfo* info = Pa_GetDeviceInfo(device->index);
  PaStreamParameters parameters{};
  parameters.device = device->index;
  parameters.sampleFormat = paInt16;
  parameters.suggestedLatency = options.latency_s > 0 ? options.latency_s : info->defaultLowInputLatency;
  const auto supported = [&](int channels) {
    parameters.channelCount = channels;
    QuietStderr quiet;
    return Pa_IsFormatSupported(&parameters, nullptr, options.sample_rate) == paFormatIsSupported;
  };
  const int wanted = std::clamp(options.channels, 1, kMaxChannels);
  channels_ = wanted;
  if (!supported(channels_)) {
    channels_ = std::clamp(device->max_input_channels, 1, kMaxChannels);
    if (channels_ == wanted || !supported(channels_))
      throw std::runtime_error("PortAudio input device \"" + device->name + "\" cannot record 16-bit audio at " +
                               std::to_string(options.sample_rate) + " Hz (its own rate is " +
                               std::to_string(static_cast<int>(device->default_sample_rate)) + " Hz)");
  }
  sample_rate_ = options.sample_rate;
  ring_ = std::make_unique<SpscRing<std::int16_t>>(
      static_cast<std::size_t>(std::max(1.0, options.buffer_s * sample_rate_)) * static_cast<std::size_t>(channels_));
  PaStream* stream = nullptr;
  PaError e;
  {
    QuietStderr quiet;
    e = Pa_OpenStream(&stream, &parameters, nullptr, options.sample_rate, paFramesPerBufferUnspecified, paNoFlag,
                      &PortAudioCaptureCallback::run, this);
  }
  if (e != paNoError)
    throw std::runtime_error("cannot open PortAudio input device \"" + device->name + "\": " + Pa_GetErrorText(e));
  stream_ = stream;
  if (const PaStreamInfo* si = Pa_GetStreamInfo(stream)) latency_s_ = si->inputLatency;
  if ((e = Pa_StartStream(stream)) != paNoError) {
    Pa_CloseStream(stream);
    stream_ = nullptr;
    throw std::runtime_error("cannot start PortAudio input device \"" + device->name + "\": " + Pa_GetErrorText(e));
  }
  description_ = "PortAudio input device \"" + device->name + "\" (" + device->host_api + ", " +
                 std::to_string(sample_rate_) + " Hz, " + std::to_string(channels_) +
                 (channels_ == 1 ? " channel" : " channels") + ", input latency " +
                 std::to_string(static_cast<int>(std::lround(latency_s_ * 1000))) + " ms)";
}

PortAudioCapture::~PortAudioCapture() {
  if (!stream_) return;
  Pa_StopStream(static_cast<PaStream*>(stream_));
  Pa_CloseStream(static_cast<PaStream*>(stream_));
}

void PortAudioCapture::on_buffer(const std::int16_t* in, unsigned long frames, double adc_ago_s, bool overflowed) {
  const std::int64_t adc_ns = to_ns(server_now()) - std::llround(std::max(adc_ago_s, 0.0) * 1e9);
  stamps_.push(Stamp{frames_recorded_, adc_ns});  // a full stamp ring only means the reader has older ones
  frames_recorded_ += frames;
  if (overflowed) device_overflows_.fetch_add(1, std::memory_order_relaxed);
  const auto channels = static_cast<std::size_t>(channels_);
  const std::size_t fit = std::min<std::size_t>(frames, ring_->writable() / channels);
  if (in) {
    ring_->write(std::span(in, fit * channels));
  } else {
    // No input this time (PortAudio may say so on an underflow): silence keeps the timing.
    for (std::size_t i = 0; i < fit * channels; ++i) ring_->push(0);
  }
  if (fit < frames) ring_overruns_.fetch_add(frames - fit, std::memory_order_relaxed);
}

std::size_t PortAudioCapture::read(std::span<std::int16_t> out) {
  while (const auto stamp = stamps_.pop()) newest_stamp_ = *stamp;
  const auto channels = static_cast<std::size_t>(channels_);
  const std::size_t n = ring_->read(out.first(out.size() / channels * channels));
  frames_taken_ += n / channels;
  return n;
}

void PortAudioCapture::discard_buffered() {
  const std::uint64_t before = ring_->read_position();
  ring_->skip_to(ring_->write_position());
  frames_taken_ += (ring_->read_position() - before) / static_cast<std::uint64_t>(channels_);
}

std::optional<ServerTime> PortAudioCapture::captured_at(std::uint64_t frame) const {
  if (!newest_stamp_) return std::nullopt;
  const double frames_after = static_cast<double>(frame) - static_cast<double>(newest_stamp_->frame);
  return from_ns(newest_stamp_->adc_ns + std::llround(frames_after * 1e9 / sample_rate_));
}

}  // namespace avspeech
