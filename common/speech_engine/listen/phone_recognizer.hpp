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
  struct Options {
    int sample_rate = 0;               // of the audio fed to add()
    SampleIndex hold = 0;              // at that rate: how long a phone must stay in the best path
                                       // (0: the data file's hold_ms), counted behind the newest
                                       // frame searched, itself 30-40 ms behind the audio added
    std::filesystem::path model_dir;   // empty: /usr/share/pocketsphinx/model/en-us
    std::filesystem::path phone_table; // empty: data/visemes/arpabet-ipa.json
    std::filesystem::path tunables;    // empty: data/speech/phone-recognition.json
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

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace avspeech
