#include "common/speech_engine/synthesis/voice_lookup.hpp"

#include <algorithm>
#include <cctype>

namespace avspeech {
namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}
}  // namespace

const VoiceInfo* find_voice(const std::vector<VoiceInfo>& voices, const std::string& wanted) {
  const std::string key = lower(wanted);
  const auto tail = [](const std::string& id) { return lower(id.substr(id.rfind('/') + 1)); };
  for (const auto& v : voices)
    if (lower(v.identifier) == key || tail(v.identifier) == key || lower(v.name) == key) return &v;
  for (const auto& v : voices)
    if (!v.languages.empty() && lower(v.languages.front()) == key) return &v;
  for (const auto& v : voices)
    for (const auto& language : v.languages)
      if (lower(language) == key) return &v;
  return nullptr;
}

}  // namespace avspeech
