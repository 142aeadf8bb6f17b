#pragma once
// Speech from festival, a synthesizer other than eSpeak NG, with the time of each of its
// phones: the ground truth the lip sync of audio from elsewhere is checked against.
#include <filesystem>
#include <string>
#include <vector>

#include "common/speech_engine/listen/pcm_format.hpp"

namespace avspeech::test {

struct FestivalPhone {
  std::string phone;  // festival's name (ARPAbet in lower case), "pau" for silence
  double start_s = 0;
  double end_s = 0;
};

struct FestivalSpeech {
  std::filesystem::path wav;        // the file festival wrote
  PcmFormat format;                 // 16 kHz (kal, ked) or 32 kHz (slt), mono, s16le
  std::vector<std::int16_t> samples;
  std::vector<FestivalPhone> phones;
};

// Runs tests/scripts/festival_say.sh (voice "kal", "ked" or "slt") into `dir`, named `name`.
// Throws std::runtime_error when festival fails.
FestivalSpeech festival_say(const std::string& text, const std::string& voice, const std::filesystem::path& dir,
                            const std::string& name);

}  // namespace avspeech::test
