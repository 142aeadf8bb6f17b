#pragma once
// Shared helpers for the tests: the shipped viseme mapping and face, an engine, and
// synthesis of a whole utterance into memory.
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "common/animation/face_model.hpp"
#include "common/timeline.hpp"
#include "common/viseme_mapping.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech::test {

// Catch2 v2 has no skip: this prints why and exits with 4, which CTest reports as skipped
// (SKIP_RETURN_CODE in tests/CMakeLists.txt), never as passed.
[[noreturn]] void skip_test(const std::string& why);

const VisemeMapping& shipped_mapping();
// data/faces/default.json of the source tree.
const animation::FaceModel& shipped_face();

// The lines of `text` that contain `needle` (for JSON-lines output).
std::vector<std::string> lines_with(const std::string& text, const std::string& needle);

// The words of `text` as an ordinary Speak of it is heard (the timeline of `cli render`, the
// same engine and default voice as the server's, faster than real time): what the words of
// the same text streamed must be.
std::vector<std::string> words_rendered(const std::string& cli, const std::string& text);

// Polls `condition` every 10 ms until it holds or `limit` has passed; returns its last value.
bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds limit);

// One engine per test binary (eSpeak NG allows one owner per process).
SpeechEngine& shared_engine();

struct Rendered {
  UtteranceId id = 0;
  int sample_rate = 0;
  std::vector<std::int16_t> samples;
  std::vector<TimelineChunk> chunks;
  UtteranceTimeline timeline{0, 1};
  SynthesisOutcome outcome;
  bool timeline_before_audio = true;  // every chunk arrived before the audio it covers
  std::string timeline_error;         // why a chunk did not continue the timeline, if one did not
};

// Synthesizes `request` to the end and returns everything the engine produced.
Rendered render(SpeechEngine& engine, SpeechRequest request);
Rendered render(SpeechRequest request);
Rendered render(const std::string& text);

}  // namespace avspeech::test
