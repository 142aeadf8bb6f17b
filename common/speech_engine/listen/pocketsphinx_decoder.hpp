#pragma once
// RAII ownership of one PocketSphinx decoder (Debian's 0.8+5prealpha C API): its configuration
// and its decoder, an utterance at a time, its best path readable while audio still arrives.
//
// PocketSphinx logs through one process-wide sink of sphinxbase; the constructor switches that
// sink off (err_set_logfp(NULL), the documented way; decoders made on several threads at once
// all store the same null) rather than pointing it at a file with "-logfn", which would open a
// file per decoder and close the previous decoder's under it.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

struct cmd_ln_s;
struct ps_decoder_s;
struct ngram_model_s;

namespace avspeech {

class PocketsphinxDecoder {
 public:
  // One phone of the best path, in frames of the current utterance (first and last inclusive).
  struct Segment {
    std::string phone;  // the model's name: "AH", "SIL", "+NSN+"
    int first_frame = 0;
    int last_frame = 0;
    friend bool operator==(const Segment&, const Segment&) = default;
  };

  // A phone loop's n-gram model, with some phones made likelier than the model has them: each
  // n-gram ending in such a phone gets `log10_bonus` added to its log10 probability.
  struct PhoneLoop {
    std::filesystem::path language_model;  // any format sphinxbase reads (en-us-phone.lm.bin)
    std::vector<std::pair<std::string, double>> log10_bonus;
  };

  // `arguments`: "-name", "value" pairs (pocketsphinx's own options, such as "-hmm" and
  // "-allphone"). With `phone_loop`, the search is that phone loop instead of what the arguments
  // name. Throws std::runtime_error when pocketsphinx refuses them or cannot load the model.
  explicit PocketsphinxDecoder(std::vector<std::string> arguments, std::optional<PhoneLoop> phone_loop = std::nullopt);
  ~PocketsphinxDecoder();
  PocketsphinxDecoder(const PocketsphinxDecoder&) = delete;
  PocketsphinxDecoder& operator=(const PocketsphinxDecoder&) = delete;

  // The audio rate and frame rate the configuration gives (16000 and 100 for en-us).
  int sample_rate() const { return sample_rate_; }
  int frame_rate() const { return frame_rate_; }

  // Starts an utterance whose frame 0 begins at the next sample processed.
  void start();
  // Decodes the next samples of the utterance (mono, at sample_rate()).
  void process(std::span<const std::int16_t> audio);
  // Ends the utterance: the last frames are decoded and the best path is final.
  void end();
  bool in_utterance() const { return in_utterance_; }
  // Between utterances: forgets what the decoder has adapted to, the cepstral mean it learned
  // from the audio so far, so that the next utterance is decoded as a new decoder would decode
  // it (DecoderPool reuses decoders).
  void reset_adaptation();

  // How many frames of the utterance the search has seen (a few fewer than the audio holds:
  // the features' deltas need the frames after).
  int frames_searched() const;
  // The best path so far (valid mid-utterance: PocketSphinx backtraces from the newest frame).
  std::vector<Segment> best_path() const;

 private:
  struct ConfigDeleter { void operator()(cmd_ln_s* config) const; };
  struct DecoderDeleter { void operator()(ps_decoder_s* decoder) const; };
  struct ModelDeleter { void operator()(ngram_model_s* model) const; };

  void use_phone_loop(const PhoneLoop& loop);

  std::unique_ptr<cmd_ln_s, ConfigDeleter> config_;
  std::unique_ptr<ps_decoder_s, DecoderDeleter> decoder_;
  // The live cepstral mean normalization as a new decoder starts it: its mean and running sum
  // and how many frames the sum holds (cmn_t's fields; cmn_live_set alone sets another count).
  struct Normalization {
    std::vector<float> mean, sum;
    int frames = 0;
  };
  Normalization initial_normalization_;
  int sample_rate_ = 0;
  int frame_rate_ = 0;
  bool in_utterance_ = false;
};

}  // namespace avspeech
