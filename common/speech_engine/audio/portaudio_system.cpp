#include "common/speech_engine/audio/portaudio_system.hpp"

#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

#include "common/speech_engine/audio/alsa_configuration.hpp"

#include <portaudio.h>

namespace avspeech {

QuietStderr::QuietStderr() : saved_(dup(STDERR_FILENO)) {
  const int null = open("/dev/null", O_WRONLY);
  if (null >= 0) {
    dup2(null, STDERR_FILENO);
    close(null);
  }
}

QuietStderr::~QuietStderr() {
  if (saved_ < 0) return;
  dup2(saved_, STDERR_FILENO);
  close(saved_);
}

PortAudioSystem::PortAudioSystem() {
  if (const auto problem = alsa_configuration_problem()) throw std::runtime_error(*problem);
  QuietStderr quiet;
  if (const PaError e = Pa_Initialize(); e != paNoError)
    throw std::runtime_error(std::string("PortAudio failed to initialise: ") + Pa_GetErrorText(e));
}

PortAudioSystem::~PortAudioSystem() { Pa_Terminate(); }

std::vector<PortAudioSystem::Device> PortAudioSystem::devices(Direction direction) const {
  std::vector<Device> out;
  const bool input = direction == Direction::input;
  const PaDeviceIndex default_device = input ? Pa_GetDefaultInputDevice() : Pa_GetDefaultOutputDevice();
  for (PaDeviceIndex i = 0; i < Pa_GetDeviceCount(); ++i) {
    const PaDeviceInfo* info = Pa_GetDeviceInfo(i);
    if (!info || (input ? info->maxInputChannels : info->maxOutputChannels) < 1) continue;
    const PaHostApiInfo* api = Pa_GetHostApiInfo(info->hostApi);
    out.push_back({i, info->name ? info->name : "", api && api->name ? api->name : "", info->maxOutputChannels,
                   info->maxInputChannels, info->defaultSampleRate, i == default_device});
  }
  return out;
}

std::optional<PortAudioSystem::Device> PortAudioSystem::find(Direction direction, const std::string& name) const {
  std::optional<Device> partial;
  for (auto& d : devices(direction)) {
    if (name.empty() ? d.is_default : d.name == name) return std::move(d);
    if (!name.empty() && !partial && d.name.find(name) != std::string::npos) partial = std::move(d);
  }
  return partial;
}

}  // namespace avspeech
