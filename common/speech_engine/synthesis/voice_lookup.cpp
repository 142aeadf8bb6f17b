#include "common/speech_engine/synthesis/voice_lookup.hpp"

#include <algorithm>
#include <cctype>
#include "common/ascii.hpp"

namespace avspeech {
namespace {
}  // namespace

const VoiceInfo* find_voice(const std::vector<VoiceInfo>& voices, const std::string& wanted) {
  const std::string key = ascii_lowercase(wanted);
  const auto tail = [](const std::string& id) { return ascii_lowercase(id.substr(id.rfind('/') + 1)); };
  for (const auto& v : voices)
    if (ascii_lowercase(v.identifier) == key || tail(v.identifier) == key || ascii_lowercase(v.name) == key) return &v;
  for (const auto& v : voices)
    if (!v.languages.empty() && ascii_lowercase(v.languages.front()) == key) return &v;
  for (const auto& v : voices)
    for (const auto& language : v.languages)
      if (ascii_lowercase(language) == key) return &v;
  return nullptr;
}

}  // namespace avspeech
