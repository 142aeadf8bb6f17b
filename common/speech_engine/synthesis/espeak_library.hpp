#pragma once
// RAII ownership of the eSpeak NG library. eSpeak NG keeps its state in globals and is
// not thread-safe: create exactly one EspeakLibrary, on the thread that will use it, and
// call it from that thread only (SpeechEngine does this).
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "common/time.hpp"
#include "common/speech_engine/synthesis/speech_request.hpp"

namespace avspeech {

// One eSpeak NG event, copied out of the library's union into plain fields.
struct EngineEvent {
  enum class Type { word, sentence, mark, phoneme, clause_end };
  Type type;
  std::int64_t sample = 0;    // counts from the start of this synthesis call
  int text_position = 0;      // 1-based code-point index into the request text
  int length = 0;             // words: length in code points
  std::string name;           // phonemes: IPA; marks: the mark's name
  std::int64_t closure = 0;   // phonemes after PhonemeAligner: a stop's closure, in samples from `sample`
};

// Where the synthesizer starts generating one phoneme (eSpeak NG's output hooks): its own
// mnemonic (not IPA), its phoneme type and the exact sample. Independent of the PHONEME
// events, which sit at a stop's release and after a vowel's onset transition.
struct PhonemeStart {
  // eSpeak NG's phoneme types (phoneme.h).
  enum Kind : int { pause = 0, vowel = 2, liquid = 3, stop = 4, voiced_stop = 5, fricative = 6,
                    voiced_fricative = 7, nasal = 8 };
  std::string mnemonic;
  int kind = pause;
  SampleIndex sample = 0;
  friend bool operator==(const PhonemeStart&, const PhonemeStart&) = default;
};

// One chunk of a synthesis call: its audio, the events that belong to it, and the phoneme
// starts the synthesizer reported while generating it (raw: a start repeats, identical,
// when eSpeak NG's command queue was full).
struct EngineChunk {
  std::span<const std::int16_t> audio;
  std::span<const EngineEvent> events;
  std::span<const PhonemeStart> starts;
  // The hooks' sample count stopped matching the audio (a voice whose generator does not
  // call them): no more starts come in this call, and positions from them are void.
  bool starts_lost = false;
};

// Receives a synthesis call chunk by chunk. Returning false cancels synthesis after this chunk.
class EngineChunkHandler {
 public:
  virtual ~EngineChunkHandler() = default;
  virtual bool on_chunk(const EngineChunk& chunk) = 0;
};

class EspeakLibrary {
 public:
  // buffer_ms: the library's chunk length; empty data_dir = the system's espeak-ng-data.
  explicit EspeakLibrary(int buffer_ms = 50, const std::filesystem::path& data_dir = {});
  ~EspeakLibrary();
  EspeakLibrary(const EspeakLibrary&) = delete;
  EspeakLibrary& operator=(const EspeakLibrary&) = delete;

  int sample_rate() const { return sample_rate_; }
  const std::vector<VoiceInfo>& voices() const { return voices_; }

  // Selects the voice and the prosody. Throws std::invalid_argument for an unknown voice.
  // `variant`: one of eSpeak NG's voice variants (espeak-ng-data/voices/!v, e.g. "f1", a
  // woman's formants and pitch) laid over the voice; empty for none.
  const VoiceInfo& configure(const SpeechRequest& request, const std::string& variant = {});

  // Synthesizes `text` in one library call, so audio, events and phoneme starts always come
  // from the same call. Returns false when the handler cancelled.
  bool synthesize(const std::string& text, bool ssml, EngineChunkHandler& handler);

 private:
  void set_punctuation(const SpeechRequest& request);

  int sample_rate_ = 0;
  std::vector<VoiceInfo> voices_;
  const VoiceInfo* loaded_voice_ = nullptr;  // loading a voice re-reads its dictionary: only on change
  std::string loaded_variant_;               // with this variant
};

}  // namespace avspeech
