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
  // The same text in the same voice with an eSpeak NG variant laid over it (a woman's
  // formants and pitch), when asked for: the warp compares each incoming frame with both
  // renditions. Its events (the same phonemes) say which of its samples match which of `audio`.
  std::vector<std::int16_t> alternate_audio;
  std::vector<EngineEvent> alternate_events;
};

// Synthesizes request.text (plain text or SSML) on the calling thread, which must own `library`;
// again with `alternate_variant` (an eSpeak NG variant, e.g. "f1") unless it is empty.
// Throws std::invalid_argument for an unknown voice or variant.
ReferenceRendition render_reference(EspeakLibrary& library, const VisemeMapping& mapping, const SpeechRequest& request,
                                    const std::string& alternate_variant = {});

}  // namespace avspeech
