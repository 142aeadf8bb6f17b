#pragma once
// RAII ownership of the eSpeak NG library. eSpeak NG keeps its state in globals and is
// not thread-safe: create exactly one EspeakLibrary, on the thread that will use it, and
// call it from that thread only (SpeechEngine does this).
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "server/speech/speech_request.hpp"

namespace avspeech {

// One eSpeak NG event, copied out of the library's union into plain fields.
struct EngineEvent {
  enum class Type { word, sentence, mark, phoneme, clause_end };
  Type type;
  std::int64_t sample = 0;    // counts from the start of this synthesis call
  int text_position = 0;      // 1-based code-point index into the request text
  int length = 0;             // words: length in code points
  std::string name;           // phonemes: IPA; marks: the mark's name
};

// Receives audio and the events that belong to it, chunk by chunk, from one synthesis
// call. Returning false cancels synthesis after this chunk.
class EngineChunkHandler {
 public:
  virtual ~EngineChunkHandler() = default;
  virtual bool on_chunk(std::span<const std::int16_t> audio, std::span<const EngineEvent> events) = 0;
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
  const VoiceInfo& configure(const SpeechRequest& request);

  // Synthesizes `text` in one library call, so audio and events always come from the
  // same call. Returns false when the handler cancelled.
  bool synthesize(const std::string& text, bool ssml, EngineChunkHandler& handler);

 private:
  int sample_rate_ = 0;
  std::vector<VoiceInfo> voices_;
  const VoiceInfo* loaded_voice_ = nullptr;  // loading a voice re-reads its dictionary: only on change
};

}  // namespace avspeech
