#pragma once
// RAII ownership of one PocketSphinx decoder (Debian's 0.8+5prealpha C API): its configuration
// and its decoder (and, normalizing the features itself, a front end of its own), an utterance at
// a time, its best path readable while audio still arrives.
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
struct fe_s;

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

  // The cepstral mean normalization done here instead of PocketSphinx's. Decoding live, its own
  // subtracts the model's -cmninit mean and only starts moving it after 3 s (and at the end of
  // each utterance), so a voice unlike the model's training speakers is heard through the wrong
  // mean for its first seconds. This one subtracts a running mean that starts as -cmninit,
  // weighted as prior_ms of frames, and follows the speech: it takes in the frames whose c0 (the
  // log energy, in the front end's units) is within speech_within of the loudest frame's so far
  // (and of -cmninit's), and forgets them beyond window_ms (their weight decays so). Silence,
  // whose cepstrum says little of the voice and the channel, would pull the mean its way. It
  // carries over from one utterance to the next, as PocketSphinx's does.
  struct MeanNormalization {
    double prior_ms = 0;
    double window_ms = 0;
    double speech_within = 0;  // 0: every frame
  };

  // `arguments`: "-name", "value" pairs (pocketsphinx's own options, such as "-hmm" and
  // "-allphone"). With `phone_loop`, the search is that phone loop instead of what the arguments
  // name; with `normalization`, the features are normalized so (the audio goes through a front
  // end of the same configuration here, then to the search as features). Throws
  // std::runtime_error when pocketsphinx refuses them or cannot load the model.
  explicit PocketsphinxDecoder(std::vector<std::string> arguments, std::optional<PhoneLoop> phone_loop = std::nullopt,
                               std::optional<MeanNormalization> normalization = std::nullopt);
  ~PocketsphinxDecoder();
  PocketsphinxDecoder(const PocketsphinxDecoder&) = delete;
  PocketsphinxDecoder& operator=(const PocketsphinxDecoder&) = delete;

  // The audio rate and frame rate the configuration gives (16000 and 100 for en-us).
  int sample_rate() const { return sample_rate_; }
  int frame_rate() const { return frame_rate_; }
  // How many samples each frame's analysis window spans (410 for en-us: 25.6 ms, frames 10 ms
  // apart), so frame f's sound is centred (window_samples() - 1) / 2 samples after its start.
  int window_samples() const { return window_samples_; }

  // Starts an utterance whose frame 0 begins at the next sample processed.
  void start();
  // Decodes the next samples of the utterance (mono, at sample_rate()).
  void process(std::span<const std::int16_t> audio);
  // Ends the utterance: the last frames are decoded and the best path is final.
  void end();
  // With a MeanNormalization only: ends the utterance and starts another at `frame` (counted from
  // the first sample processed since start()), fed again the normalized features kept from there
  // (see keep_from()). The front end and the running mean go on as if nothing happened, so the
  // frames fed again are exactly those decoded before.
  void restart_at(std::int64_t frame);
  // The features before `frame` are no longer needed for restart_at() or take_warp().
  void keep_from(std::int64_t frame);

  // Vocal tract length normalization, with a MeanNormalization only. offer_warp(), right after
  // start(): the audio also goes through a second front end whose filters are warped by
  // `factor` (PocketSphinx's inverse_linear warp: a frequency f is read as f / factor, so a
  // factor above 1 brings a shorter vocal tract's formants, a woman's or a child's, down to the
  // model's), normalized by a running mean of its own, and kept beside the features searched.
  // take_warp(): as restart_at(frame), but the new utterance searches the warped features, and
  // only they are made from then on, until the next start() (or reset_adaptation()), which
  // starts unwarped again; drop_warp(): the warped ones are no longer made.
  void offer_warp(double factor);
  void take_warp(std::int64_t frame);
  void drop_warp();
  bool warp_offered() const { return warped_ != nullptr; }
  bool in_utterance() const { return in_utterance_; }
  // Between utterances: forgets what the decoder has adapted to, the cepstral mean it learned
  // from the audio so far (its own running mean, or PocketSphinx's), so that the next utterance
  // is decoded as a new decoder would decode it (DecoderPool reuses decoders).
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
  struct FrontEndDeleter { void operator()(fe_s* fe) const; };

  // The running cepstral mean: the sums of the loud frames' cepstra, their weight, and the
  // loudest c0 so far.
  struct RunningMean {
    std::vector<double> sum;
    double weight = 0;
    double peak_c0 = 0;
  };
  // A front end, the running mean that normalizes its frames, and the normalized frames kept
  // from kept_first on (for a restart).
  struct FeaturePath {
    std::unique_ptr<cmd_ln_s, ConfigDeleter> config;  // a warped one's own (none: the decoder's)
    bool warped = false;
    std::unique_ptr<fe_s, FrontEndDeleter> front_end;
    RunningMean mean;
    std::vector<float> kept;
    std::int64_t kept_first = 0;
    std::int64_t frames = 0;  // made since start()
  };

  void use_phone_loop(const PhoneLoop& loop);
  void use_normalization(const MeanNormalization& normalization);
  // A front end of the decoder's configuration, unwarped.
  std::unique_ptr<fe_s, FrontEndDeleter> make_front_end();
  std::unique_ptr<cmd_ln_s, ConfigDeleter> warped_config(const std::string& warp_params) const;
  FeaturePath warped_path(double factor);
  // `audio` through `path`'s front end, its frames normalized and kept, and searched if `search`.
  void feed(FeaturePath& path, std::span<const std::int16_t> audio, bool search);
  // The front end's frames in `cepstra_` (ceplen values each), normalized and kept.
  void normalize_and_keep(FeaturePath& path, int frames);
  void search_rows(std::vector<float*>& rows);

  std::vector<std::string> arguments_;
  std::unique_ptr<cmd_ln_s, ConfigDeleter> config_;
  std::unique_ptr<ps_decoder_s, DecoderDeleter> decoder_;
  // The live cepstral mean normalization as a new decoder starts it: its mean and running sum
  // and how many frames the sum holds (cmn_t's fields; cmn_live_set alone sets another count).
  struct Normalization {
    std::vector<float> mean, sum;
    int frames = 0;
  };
  Normalization initial_normalization_;
  // With a MeanNormalization: the features searched, and the warped ones while offered.
  // (Held by pointer: clang checks std::optional's constructibility of a nested struct with
  // default member initializers before the enclosing class is complete, and refuses it.)
  std::unique_ptr<FeaturePath> features_;
  std::unique_ptr<FeaturePath> warped_;
  MeanNormalization normalization_;
  double prior_frames_ = 0, window_frames_ = 0;
  int ceplen_ = 0;
  std::vector<float> cepstra_;  // the front end's frames' scratch
  RunningMean initial_mean_;    // as use_normalization() starts it, for reset_adaptation()
  int sample_rate_ = 0;
  int frame_rate_ = 0;
  int window_samples_ = 0;
  bool in_utterance_ = false;
};

}  // namespace avspeech
