#pragma once
#include <string>
#include <vector>

#include "common/speech_engine/synthesis/speech_request.hpp"

namespace avspeech {

// The voice matching `wanted`: its identifier ("gmw/en-US"), the identifier's last part
// ("en-US"), its name, or a language code, all case-insensitive. nullptr when none does.
const VoiceInfo* find_voice(const std::vector<VoiceInfo>& voices, const std::string& wanted);

}  // namespace avspeech
