#include "common/speech_engine/audio/alsa_configuration.hpp"

#include <cstdlib>

#include <alsa/asoundlib.h>

namespace avspeech {

std::optional<std::string> alsa_configuration_problem() {
  const char* path = std::getenv("ALSA_CONFIG_PATH");
  const std::string where = path ? std::string("ALSA_CONFIG_PATH=") + path : std::string("the ALSA configuration");
  if (const int e = snd_config_update(); e < 0)
    return "ALSA cannot read its configuration (" + where + "): " + snd_strerror(e);
  snd_config_t* pcm = nullptr;
  if (!snd_config || snd_config_search(snd_config, "pcm", &pcm) < 0)
    return where + " defines no ALSA PCM devices (PortAudio would abort on it)";
  return std::nullopt;
}

}  // namespace avspeech
