#pragma once
// PortAudio's ALSA host API aborts the whole process (an assert in BuildDeviceList, PortAudio
// v19.6) when ALSA's configuration defines no PCM devices, e.g. ALSA_CONFIG_PATH naming an
// empty file. So the configuration is checked before PortAudio is started.
#include <optional>
#include <string>

namespace avspeech {

// Why PortAudio must not be started on this ALSA configuration, or nothing when it may.
std::optional<std::string> alsa_configuration_problem();

}  // namespace avspeech
