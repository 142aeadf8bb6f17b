#pragma once
// The voice and prosody fields that Speak and OpenStream share, as a SpeechRequest.
#include <string>

#include "avspeech/v1/protocol.pb.h"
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
  if (m.has_pitch_range()) r.pitch_range = m.pitch_range();
  switch (m.punctuation()) {
    case v1::PUNCTUATION_SOME: r.punctuation = SpokenPunctuation::some; break;
    case v1::PUNCTUATION_ALL: r.punctuation = SpokenPunctuation::all; break;
    default: r.punctuation = SpokenPunctuation::none; break;
  }
  r.punctuation_characters = m.punctuation_characters();
  return r;
}

}  // namespace avspeech
