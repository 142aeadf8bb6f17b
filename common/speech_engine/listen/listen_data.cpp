#include "common/speech_engine/listen/listen_data.hpp"

#include "common/data_files.hpp"

namespace avspeech {

std::shared_ptr<const ListenData> ListenData::load(const std::filesystem::path& data_dir, int sample_rate) {
  return std::make_shared<const ListenData>(
      ListenData{sample_rate, TranscriptAligner::Options::load(find_data_file("speech/transcript-alignment.json", data_dir), sample_rate),
                 PhoneRecognizer::load_data(data_dir)});
}

}  // namespace avspeech
