#pragma once
// The data files that audio from elsewhere is analysed with (the transcript aligner's tunables,
// the phone recognizer's tunables and phone table), found in the program's data directory and
// read once, at start-up: a missing or broken file stops the program there, with its name, rather
// than failing every utterance that needs it; and every utterance then uses the same values.
#include <filesystem>
#include <memory>

#include "common/speech_engine/listen/phone_recognizer.hpp"
#include "common/speech_engine/listen/transcript_aligner.hpp"

namespace avspeech {

struct ListenData {
  int sample_rate = 0;  // the engine's, which the aligner's options are in samples of
  // speech/transcript-alignment.json, at that rate.
  TranscriptAligner::Options aligner;
  // speech/phone-recognition.json and visemes/arpabet-ipa.json.
  std::shared_ptr<const PhoneRecognizer::Data> recognizer;

  // The files as find_data_file finds them (`data_dir` first, when given); `sample_rate`: the
  // engine's. Throws (std::runtime_error, std::invalid_argument) naming the file that is
  // missing or malformed.
  static std::shared_ptr<const ListenData> load(const std::filesystem::path& data_dir, int sample_rate);
};

}  // namespace avspeech
