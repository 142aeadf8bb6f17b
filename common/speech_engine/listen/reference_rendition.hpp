#pragma once
// eSpeak NG's own rendition of a transcript: its audio and its refined events (PhonemeAligner's
// output, so each phoneme starts where eSpeak NG's sound changes). The transcript aligner warps
// these onto audio of the same words from elsewhere.
#include <string>
#include <vector>

#include "common/viseme_mapping.hpp"
#include "common/speech_engine/synthesis/espeak_library.hpp"
#include "common/speech_engine/synthesis/speech_request.hpp"

namespace avspeech {

struct ReferenceRendition {
  int sample_rate = 0;
  std::vector<std::int16_t> audio;
  std::vector<EngineEvent> events;  // phonemes, words, sentences, marks; positions in `audio`
  std::string language;             // the voice's first language ("en-us"), for the mapping
};

// Synthesizes request.text (plain text or SSML) on the calling thread, which must own `library`.
// Throws std::invalid_argument for an unknown voice.
ReferenceRendition render_reference(EspeakLibrary& library, const VisemeMapping& mapping, const SpeechRequest& request);

}  // namespace avspeech
