#pragma once
// Without a transcript: phone-loop recognition of the incoming audio with PocketSphinx (its
// en-us acoustic model and phone language model, Debian's pocketsphinx-en-us), the phones mapped
// to IPA by data/visemes/arpabet-ipa.json and so to visemes by the usual mapping. Decoded online:
// a phone is final once the decoder's best path has kept it for the hold.
#include <filesystem>
#include <memory>

#include "common/speech_engine/listen/decoder_pool.hpp"

#include "common/speech_engine/listen/phoneme_finder.hpp"

namespace avspeech {

class PhoneRecognizer final : public PhonemeFinder {
 public:
  // Its data files, read and checked once (a program does it at start-up, so that a broken
  // file stops it there) and shared by every recognizer made with them.
  class Data;
  // `tunables`: phone-recognition.json; `phone_table`: arpabet-ipa.json. Throws
  // std::runtime_error when one is missing or malformed.
  static std::shared_ptr<const Data> load_data_files(const std::filesystem::path& tunables,
                                                     const std::filesystem::path& phone_table);
  // The shipped files, found as find_data_file finds them (data_dir first, when given).
  static std::shared_ptr<const Data> load_data(const std::filesystem::path& data_dir = {});

  struct Options {
    int sample_rate = 0;               // of the audio fed to add()
    SampleIndex hold = 0;              // at that rate: how long a phone must stay in the best path
                                       // (0: the data file's hold_ms), counted behind the newest
                                       // frame searched, itself 30-40 ms behind the audio added
    std::filesystem::path model_dir;   // empty: /usr/share/pocketsphinx/model/en-us
    std::shared_ptr<const Data> data;  // none: load_data() (the shipped files, read now)
    // Where its decoder is borrowed from and given back to (none: made for this one alone).
    std::shared_ptr<DecoderPool> decoders;
  };
  explicit PhoneRecognizer(Options options);  // throws std::runtime_error when the model is missing
  // Has `options.decoders` make a decoder for recognizers like this one now, in the background.
  static void prepare(const Options& options);
  ~PhoneRecognizer() override;

  void add(std::span<const std::int16_t> audio) override;
  void take(std::vector<EngineEvent>& out) override;
  SampleIndex settled() const override;
  void skip_to(SampleIndex until) override;
  void finish(SampleIndex end) override;

  // Whether the voice was heard as high and is searched in warped features (vocal_tract).
  bool warped() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace avspeech
