#pragma once
// speech-dispatcher's speech parameters (its SET block: rate, pitch, volume, voice,
// language, punctuation and spelling) kept between messages, and what a message becomes
// for avspeechd: a Speak request in SSML with the voice and prosody they ask for.
#include <optional>
#include <string>
#include <vector>

#include "avspeech/v1/protocol.pb.h"
#include "client/speechd/module_options.hpp"
#include "client/speechd/module_protocol.hpp"

namespace avspeech::speechd {

class VoiceSettings {
 public:
  explicit VoiceSettings(const ModuleOptions& options) : options_(options) {}

  // One name=value of a SET block. False for a value that does not fit its name (the
  // block is then answered "invalid parameter"); names this module has no use for are
  // taken and ignored, so that a newer speech-dispatcher's extra parameters do no harm.
  bool set(const std::string& name, const std::string& value);

  // The Speak for `message`. `voices` (avspeechd's, as it listed them) decide the voice: the
  // synthesis voice asked for if avspeechd has it, else one for the language, else the
  // server's default, so that a voice name from another synthesizer still speaks.
  v1::Speak speak(const SpeakCommand& message, const std::vector<v1::Voice>& voices) const;

 private:
  std::string voice_for(const std::vector<v1::Voice>& voices) const;

  const ModuleOptions& options_;
  int rate_ = 0, pitch_ = 0, pitch_range_ = 0, volume_ = 0;  // speech-dispatcher's -100..100
  std::string punctuation_ = "none";                          // none, some, most, all
  bool spelling_ = false;
  std::string language_, synthesis_voice_;  // empty: not set (speech-dispatcher's NULL)
};

// avspeechd's voices as speech-dispatcher lists them (name, first language, no variant), those
// of the language (and variant) asked for: "en" matches "en-us".
std::vector<reply::VoiceLine> voice_lines(const std::vector<v1::Voice>& voices, const ListVoicesCommand& wanted);

// Message text as SSML: a character, a key name or an icon name becomes an utterance of its
// own; text (already SSML from speech-dispatcher) is spelled out letter by letter when
// `spell` is set, its markup (marks included) kept.
std::string message_ssml(const SpeakCommand& message, bool spell);

}  // namespace avspeech::speechd
