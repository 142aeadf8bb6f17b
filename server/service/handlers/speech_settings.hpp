#pragma once
// The voice and prosody fields that Speak and OpenStream share, as a SpeechRequest.
#include <string>

#include "common/speech_engine/synthesis/speech_request.hpp"

namespace avspeech {

template <typename SpeechMessage>  // v1::Speak or v1::OpenStream
SpeechRequest speech_settings(const SpeechMessage& m, const std::string& default_voice) {
  SpeechRequest r;
  r.ssml = m.ssml();
  r.voice = m.voice().empty() ? default_voice : m.voice();
  if (m.has_rate()) r.rate_wpm = m.rate();
  if (m.has_pitch()) r.pitch = m.pitch();
  if (m.has_volume()) r.volume = m.volume();
  return r;
}

}  // namespace avspeech
