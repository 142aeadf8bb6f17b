#pragma once
// What a caller asks the speech engine for, and what voices it offers.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace avspeech {

// Which punctuation eSpeak NG speaks by name.
enum class SpokenPunctuation : std::uint8_t { none, some, all };

struct SpeechRequest {
  std::string text;      // UTF-8 plain text, or SSML when `ssml` is set
  bool ssml = false;
  std::string voice;     // name, identifier or language code; empty = the engine's default
  int rate_wpm = 175;    // capped to the range that keeps eSpeak NG's events exact
  int pitch = 50;        // 0..100
  int volume = 100;      // 0..200
  int pitch_range = 50;  // 0..100
  SpokenPunctuation punctuation = SpokenPunctuation::none;
  std::string punctuation_characters;  // UTF-8; the ones spoken with SpokenPunctuation::some
};

enum class VoiceGender : std::uint8_t { unknown, male, female };

// "male", "female" or "unknown": the protocol's Voice.gender.
constexpr std::string_view gender_name(VoiceGender gender) {
  switch (gender) {
    case VoiceGender::male: return "male";
    case VoiceGender::female: return "female";
    case VoiceGender::unknown: break;
  }
  return "unknown";
}

struct VoiceInfo {
  std::string name;                    // "English (America)"
  std::string identifier;              // "gmw/en-US"
  std::vector<std::string> languages;  // most preferred first, e.g. {"en-us", "en"}
  VoiceGender gender = VoiceGender::unknown;
  int age = 0;
};

// Limits the engine enforces before synthesis starts.
struct SpeechLimits {
  static constexpr int kMinRateWpm = 80;
  static constexpr int kMaxRateWpm = 449;  // from 450 wpm libsonic moves events off their audio
  std::size_t max_text_bytes = 1 << 20;
  static constexpr std::size_t kMaxPunctuationBytes = 64;
};

}  // namespace avspeech
