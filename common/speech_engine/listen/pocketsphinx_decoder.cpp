#include "common/speech_engine/listen/pocketsphinx_decoder.hpp"

#include <pocketsphinx.h>
#include <sphinxbase/cmn.h>
#include <sphinxbase/err.h>
#include <sphinxbase/fe.h>
#include <sphinxbase/feat.h>
#include <sphinxbase/ngram_model.h>

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace avspeech {

// The front end's frames are handed to the search as they come (Debian's sphinxbase is built
// without FIXED_POINT).
static_assert(std::is_same_v<mfcc_t, float>);

void PocketsphinxDecoder::ConfigDeleter::operator()(cmd_ln_s* config) const { cmd_ln_free_r(config); }
void PocketsphinxDecoder::DecoderDeleter::operator()(ps_decoder_s* decoder) const { ps_free(decoder); }
void PocketsphinxDecoder::ModelDeleter::operator()(ngram_model_s* model) const { ngram_model_free(model); }
void PocketsphinxDecoder::FrontEndDeleter::operator()(fe_s* fe) const { fe_free(fe); }

namespace {

// A file in memory (memfd), named by a path sphinxbase can open: its n-gram models are read
// and written by file name only, and the biased model needs no disk and leaves nothing behind.
class MemoryFile {
 public:
  explicit MemoryFile(const char* name) : fd_(memfd_create(name, MFD_CLOEXEC)) {
    if (fd_ < 0) throw std::runtime_error("memfd_create failed");
  }
  ~MemoryFile() { ::close(fd_); }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;

  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }
  std::string read() const {
    std::string text;
    char buffer[65536];
    for (off_t at = 0;;) {
      const ssize_t n = ::pread(fd_, buffer, sizeof buffer, at);
      if (n < 0) throw std::runtime_error("reading a memory file failed");
      if (n == 0) return text;
      text.append(buffer, static_cast<std::size_t>(n));
      at += n;
    }
  }
  void write(const std::string& text) const {
    for (std::size_t at = 0; at < text.size();) {
      const ssize_t n = ::pwrite(fd_, text.data() + at, text.size() - at, static_cast<off_t>(at));
      if (n <= 0) throw std::runtime_error("writing a memory file failed");
      at += static_cast<std::size_t>(n);
    }
  }

 private:
  int fd_;
};

// ARPA text with the bonus added to every n-gram that ends in a favoured phone (its log10
// probability, the line's first field; -99, sphinxbase's "impossible", stays so).
std::string biased_arpa(const std::string& arpa, const std::map<std::string, double>& bonus) {
  std::istringstream in(arpa);
  std::ostringstream out;
  std::string line;
  bool in_ngrams = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '\\') {
      in_ngrams = line.ends_with("-grams:");
    } else if (in_ngrams && !line.empty()) {
      const auto first_tab = line.find('\t');
      const auto second_tab = line.find('\t', first_tab + 1);
      if (first_tab != std::string::npos) {
        const std::string words = line.substr(first_tab + 1, second_tab == std::string::npos ? std::string::npos
                                                                                             : second_tab - first_tab - 1);
        const auto last_space = words.rfind(' ');
        const auto it = bonus.find(last_space == std::string::npos ? words : words.substr(last_space + 1));
        const double log10_p = std::stod(line.substr(0, first_tab));
        if (it != bonus.end() && log10_p > -98) {
          char number[32];
          std::snprintf(number, sizeof number, "%.4f", log10_p + it->second);
          line = number + line.substr(first_tab);
        }
      }
    }
    out << line << '\n';
  }
  return out.str();
}

// sphinxbase's frequency warps keep their parameters in file-scope statics, which the making of
// every front end writes (a decoder makes one of its own too): front ends are made one at a time,
// whichever thread makes them (the decoder pool makes decoders in the background). ps_init holds
// the lock as well, so a front end wanted meanwhile waits for a model's loading (60-130 ms; at
// the start of an utterance the look-ahead covers it).
std::mutex& front_end_making() {
  static std::mutex lock;
  return lock;
}

// Pointers to each frame's row of `frames` (ceplen values each).
std::vector<mfcc_t*> rows_of(float* frames, std::size_t count, int ceplen) {
  std::vector<mfcc_t*> rows(count);
  for (std::size_t f = 0; f < count; ++f) rows[f] = frames + f * static_cast<std::size_t>(ceplen);
  return rows;
}

std::string joined(const std::vector<std::string>& arguments) {
  std::string text;
  for (const auto& a : arguments) text += (text.empty() ? "" : " ") + a;
  return text;
}

}  // namespace

PocketsphinxDecoder::PocketsphinxDecoder(std::vector<std::string> arguments, std::optional<PhoneLoop> phone_loop,
                                         std::optional<MeanNormalization> normalization) {
  // Before parsing: the parser itself logs the whole configuration.
  err_set_logfp(nullptr);
  // The parser copies the values it keeps, so the strings need only outlive this call.
  std::vector<char*> argv;
  argv.reserve(arguments.size());
  for (auto& a : arguments) argv.push_back(a.data());
  config_.reset(cmd_ln_parse_r(nullptr, ps_args(), static_cast<int32>(argv.size()), argv.data(), TRUE));
  if (!config_) throw std::runtime_error("pocketsphinx refused its options: " + joined(arguments));
  arguments_ = arguments;
  {
    const std::lock_guard<std::mutex> making(front_end_making());
    decoder_.reset(ps_init(config_.get()));
  }
  if (!decoder_) throw std::runtime_error("pocketsphinx could not load its model (" + joined(arguments) + ")");
  if (phone_loop) use_phone_loop(*phone_loop);
  if (normalization) use_normalization(*normalization);
  sample_rate_ = static_cast<int>(cmd_ln_float_r(config_.get(), "-samprate"));
  frame_rate_ = static_cast<int>(cmd_ln_int_r(config_.get(), "-frate"));
  window_samples_ = static_cast<int>(std::lround(cmd_ln_float_r(config_.get(), "-wlen") * sample_rate_));
  if (sample_rate_ <= 0 || frame_rate_ <= 0 || sample_rate_ % frame_rate_ != 0)
    throw std::runtime_error("pocketsphinx: a sample rate that is not a whole number of frames");
  if (const cmn_t* cmn = ps_get_feat(decoder_.get())->cmn_struct; cmn && cmn->cmn_mean && cmn->sum) {
    const auto n = static_cast<std::size_t>(cmn->veclen);
    initial_normalization_ = {std::vector<float>(cmn->cmn_mean, cmn->cmn_mean + n),
                              std::vector<float>(cmn->sum, cmn->sum + n), cmn->nframe};
  }
}

void PocketsphinxDecoder::reset_adaptation() {
  if (in_utterance_) throw std::logic_error("PocketsphinxDecoder::reset_adaptation inside an utterance");
  if (features_) {
    // A new front end too (a millisecond's work, unlike the model): its noise estimate goes on
    // from one utterance to the next.
    features_->front_end = make_front_end();
    features_->mean = initial_mean_;
    warped_.reset();
  }
  cmn_t* cmn = ps_get_feat(decoder_.get())->cmn_struct;
  const Normalization& n = initial_normalization_;
  if (!cmn || n.mean.size() != static_cast<std::size_t>(cmn->veclen)) return;
  std::copy(n.mean.begin(), n.mean.end(), cmn->cmn_mean);
  std::copy(n.sum.begin(), n.sum.end(), cmn->sum);
  cmn->nframe = n.frames;
}

PocketsphinxDecoder::~PocketsphinxDecoder() {
  // The phone loop of this PocketSphinx frees its last best path only when it backtraces again,
  // and not in ps_free() (upstream fixed that in 2018, commit 3289301a): an empty utterance's
  // backtrace frees it and allocates nothing.
  try {
    end();
    if (ps_start_utt(decoder_.get()) >= 0) {
      if (ps_seg_t* seg = ps_seg_iter(decoder_.get())) ps_seg_free(seg);
      ps_end_utt(decoder_.get());
    }
  } catch (const std::exception&) {
    // Only a few bytes are left behind.
  }
}

void PocketsphinxDecoder::use_phone_loop(const PhoneLoop& loop) {
  const std::string name = loop.language_model.string();
  // Read as ps_set_allphone_file() reads the -allphone model: the decoder's configuration (its
  // -lw, -wip) and its log base.
  std::unique_ptr<ngram_model_s, ModelDeleter> model(
      ngram_model_read(config_.get(), name.c_str(), NGRAM_AUTO, ps_get_logmath(decoder_.get())));
  if (!model) throw std::runtime_error("pocketsphinx could not read the phone model " + name);
  if (!loop.log10_bonus.empty()) {
    const MemoryFile original("avspeech-phone-lm"), biased("avspeech-phone-lm-biased");
    if (ngram_model_write(model.get(), original.path().c_str(), NGRAM_ARPA) < 0)
      throw std::runtime_error("pocketsphinx could not write the phone model as text");
    biased.write(biased_arpa(original.read(), {loop.log10_bonus.begin(), loop.log10_bonus.end()}));
    model.reset(ngram_model_read(config_.get(), biased.path().c_str(), NGRAM_ARPA, ps_get_logmath(decoder_.get())));
    if (!model) throw std::runtime_error("pocketsphinx could not read the biased phone model");
  }
  // The search keeps its own reference to the model.
  if (ps_set_allphone(decoder_.get(), "phones", model.get()) < 0 || ps_set_search(decoder_.get(), "phones") < 0)
    throw std::runtime_error("pocketsphinx could not set up the phone loop");
}

void PocketsphinxDecoder::use_normalization(const MeanNormalization& normalization) {
  if (!(normalization.prior_ms > 0) || !(normalization.window_ms >= normalization.prior_ms))
    throw std::invalid_argument("pocketsphinx: a mean normalization needs 0 < prior_ms <= window_ms");
  const double frames_per_ms = cmd_ln_int_r(config_.get(), "-frate") / 1000.0;
  prior_frames_ = normalization.prior_ms * frames_per_ms;
  window_frames_ = normalization.window_ms * frames_per_ms;
  // The same front end as the decoder's own (the configuration holds the model's feat.params by
  // now), whose frames reach the search unnormalized: its feature computation does no CMN.
  features_ = std::make_unique<FeaturePath>();
  features_->front_end = make_front_end();
  // (feat.params's -cmn overrides any given as an option, so the feature object is told.)
  ps_get_feat(decoder_.get())->cmn = CMN_NONE;
  normalization_ = normalization;
  ceplen_ = fe_get_output_size(features_->front_end.get());
  RunningMean& mean = initial_mean_;
  mean.sum.assign(static_cast<std::size_t>(ceplen_), 0.0);
  // The model's -cmninit ("41.00,-5.29,..."), missing values 0 as PocketSphinx takes them.
  if (const char* init = cmd_ln_str_r(config_.get(), "-cmninit")) {
    std::istringstream in(init);
    std::string value;
    for (std::size_t i = 0; i < mean.sum.size() && std::getline(in, value, ','); ++i)
      mean.sum[i] = std::stod(value) * prior_frames_;
  }
  mean.weight = prior_frames_;
  mean.peak_c0 = mean.sum[0] / mean.weight;
  features_->mean = initial_mean_;
}

std::unique_ptr<fe_s, PocketsphinxDecoder::FrontEndDeleter> PocketsphinxDecoder::make_front_end() {
  const std::lock_guard<std::mutex> making(front_end_making());
  std::unique_ptr<fe_s, FrontEndDeleter> made(fe_init_auto_r(config_.get()));
  if (!made) throw std::runtime_error("pocketsphinx could not make a front end");
  return made;
}

std::unique_ptr<cmd_ln_s, PocketsphinxDecoder::ConfigDeleter> PocketsphinxDecoder::warped_config(
    const std::string& warp_params) const {
  // The decoder's own arguments and its model's feat.params, as ps_init merged them into
  // config_, with the warp: config_ itself is never changed, since its front ends keep
  // pointers to its strings.
  std::vector<std::string> arguments = arguments_;
  arguments.insert(arguments.end(), {"-warp_type", "inverse_linear", "-warp_params", warp_params});
  std::vector<char*> argv;
  for (auto& a : arguments) argv.push_back(a.data());
  std::unique_ptr<cmd_ln_s, ConfigDeleter> config(
      cmd_ln_parse_r(nullptr, ps_args(), static_cast<int32>(argv.size()), argv.data(), FALSE));
  if (!config) throw std::runtime_error("pocketsphinx refused a warp of " + warp_params);
  const char* given = cmd_ln_str_r(config_.get(), "-featparams");
  const char* model = cmd_ln_str_r(config_.get(), "-hmm");
  const std::string feat_params = given ? std::string(given) : model ? std::string(model) + "/feat.params" : std::string();
  if (!feat_params.empty() && ::access(feat_params.c_str(), R_OK) == 0 &&
      !cmd_ln_parse_file_r(config.get(), ps_args(), feat_params.c_str(), FALSE))
    throw std::runtime_error("pocketsphinx could not read " + feat_params);
  return config;
}

PocketsphinxDecoder::FeaturePath PocketsphinxDecoder::warped_path(double factor) {
  char text[32];
  const auto written = std::to_chars(text, text + sizeof text, factor, std::chars_format::fixed, 4);
  const std::string params(text, written.ptr);
  FeaturePath path;
  path.config = warped_config(params);
  {
    const std::lock_guard<std::mutex> making(front_end_making());
    // The warp reads its parameters only when they differ from the last ones it read, and a
    // front end made without a warp since then has left it off: so first a neutral warp of 1.
    const auto neutral = warped_config("1");
    std::unique_ptr<fe_s, FrontEndDeleter> primer(fe_init_auto_r(neutral.get()));
    path.front_end.reset(fe_init_auto_r(path.config.get()));
  }
  if (!path.front_end) throw std::runtime_error("pocketsphinx could not make a warped front end");
  path.warped = true;
  path.mean = initial_mean_;
  return path;
}

void PocketsphinxDecoder::normalize_and_keep(FeaturePath& path, int frames) {
  if (frames <= 0) return;
  const auto n = static_cast<std::size_t>(ceplen_);
  RunningMean& mean = path.mean;
  for (std::size_t f = 0; f < static_cast<std::size_t>(frames); ++f) {
    float* c = cepstra_.data() + f * n;
    mean.peak_c0 = std::max(mean.peak_c0, static_cast<double>(c[0]));
    if (normalization_.speech_within <= 0 || c[0] >= mean.peak_c0 - normalization_.speech_within) {
      for (std::size_t i = 0; i < n; ++i) mean.sum[i] += c[i];
      mean.weight += 1;
    }
    for (std::size_t i = 0; i < n; ++i) c[i] = static_cast<float>(c[i] - mean.sum[i] / mean.weight);
    if (mean.weight > window_frames_) {
      const double keep = window_frames_ / mean.weight;
      for (double& x : mean.sum) x *= keep;
      mean.weight = window_frames_;
    }
  }
  path.kept.insert(path.kept.end(), cepstra_.begin(), cepstra_.begin() + static_cast<std::ptrdiff_t>(frames) * ceplen_);
  path.frames += frames;
}

void PocketsphinxDecoder::search_rows(std::vector<mfcc_t*>& rows) {
  // A few frames at a time, as the audio comes: given many at once at the start of an utterance
  // (the 18 or more frames a restart feeds again), this PocketSphinx decoded the rest of the
  // utterance differently from the way it had the first time, and worse (with a hold of 140 ms
  // the paragraph of tests/test_phone_recognizer.cpp lost 4.7 points of frames); two at a time,
  // a restart at a pause decodes the frames after it as before. (The search reads the frames and
  // does not write them.)
  constexpr std::size_t kAtOnce = 2;
  for (std::size_t at = 0; at < rows.size(); at += kAtOnce)
    if (ps_process_cep(decoder_.get(), rows.data() + at, static_cast<int>(std::min(kAtOnce, rows.size() - at)), FALSE,
                       FALSE) < 0)
      throw std::runtime_error("pocketsphinx failed to decode features");
}

void PocketsphinxDecoder::start() {
  if (in_utterance_) end();
  // A new stream as well as a new utterance: otherwise the segments' frames count on from the
  // previous utterance's (ps_seg_frames adds the stream's offset).
  if (ps_start_stream(decoder_.get()) < 0 || ps_start_utt(decoder_.get()) < 0)
    throw std::runtime_error("pocketsphinx could not start an utterance");
  if (features_) {
    if (features_->warped) {
      // The warp taken was the last utterance's voice's: this one starts unwarped, as new.
      features_->front_end = make_front_end();
      features_->config.reset();
      features_->warped = false;
      features_->mean = initial_mean_;
    }
    if (fe_start_utt(features_->front_end.get()) < 0) throw std::runtime_error("pocketsphinx's front end could not start");
    features_->kept.clear();
    features_->kept_first = 0;
    features_->frames = 0;
    warped_.reset();
  }
  in_utterance_ = true;
}

void PocketsphinxDecoder::offer_warp(double factor) {
  if (!features_ || !in_utterance_ || features_->frames > 0 || !(factor > 0))
    throw std::logic_error("PocketsphinxDecoder::offer_warp: a positive factor, right after start()");
  FeaturePath warped = warped_path(factor);
  if (fe_start_utt(warped.front_end.get()) < 0) throw std::runtime_error("pocketsphinx's front end could not start");
  warped_ = std::make_unique<FeaturePath>(std::move(warped));
}

void PocketsphinxDecoder::take_warp(std::int64_t frame) {
  if (!warped_) throw std::logic_error("PocketsphinxDecoder::take_warp without a warp offered");
  features_ = std::move(warped_);
  warped_.reset();
  restart_at(frame);
}

void PocketsphinxDecoder::drop_warp() { warped_.reset(); }

void PocketsphinxDecoder::feed(FeaturePath& path, std::span<const std::int16_t> audio, bool search) {
  // The front end keeps what does not fill a frame for the next call.
  const std::int16_t* samples = audio.data();
  std::size_t left = audio.size();
  const auto n = static_cast<std::size_t>(ceplen_);
  while (left > 0) {
    int frames = static_cast<int>(left / static_cast<std::size_t>(sample_rate_ / frame_rate_)) + 2;
    cepstra_.resize(static_cast<std::size_t>(frames) * n);
    std::vector<mfcc_t*> rows = rows_of(cepstra_.data(), static_cast<std::size_t>(frames), ceplen_);
    const std::size_t before = left;
    if (fe_process_frames(path.front_end.get(), &samples, &left, rows.data(), &frames, nullptr) < 0)
      throw std::runtime_error("pocketsphinx's front end failed");
    normalize_and_keep(path, frames);
    rows.resize(static_cast<std::size_t>(std::max(frames, 0)));
    if (search) search_rows(rows);
    if (left == before && frames == 0) break;
  }
}

void PocketsphinxDecoder::process(std::span<const std::int16_t> audio) {
  if (!in_utterance_) throw std::logic_error("PocketsphinxDecoder::process outside an utterance");
  if (audio.empty()) return;
  if (features_) {
    feed(*features_, audio, true);
    if (warped_) feed(*warped_, audio, false);
    return;
  }
  if (ps_process_raw(decoder_.get(), audio.data(), audio.size(), FALSE, FALSE) < 0)
    throw std::runtime_error("pocketsphinx failed to decode audio");
}

void PocketsphinxDecoder::end() {
  if (!in_utterance_) return;
  in_utterance_ = false;
  if (features_) {
    // The last samples, padded to a frame.
    warped_.reset();
    cepstra_.resize(static_cast<std::size_t>(ceplen_));
    int32 frames = 0;
    if (fe_end_utt(features_->front_end.get(), cepstra_.data(), &frames) < 0)
      throw std::runtime_error("pocketsphinx's front end failed");
    normalize_and_keep(*features_, frames);
    std::vector<mfcc_t*> rows = rows_of(cepstra_.data(), static_cast<std::size_t>(std::max(frames, 0)), ceplen_);
    search_rows(rows);
  }
  if (ps_end_utt(decoder_.get()) < 0) throw std::runtime_error("pocketsphinx could not end its utterance");
}

void PocketsphinxDecoder::restart_at(std::int64_t frame) {
  if (!features_ || !in_utterance_)
    throw std::logic_error("PocketsphinxDecoder::restart_at without a normalization or an utterance");
  // The search's utterance ends (its last frames padded as at any end); the front end's does not.
  in_utterance_ = false;
  if (ps_end_utt(decoder_.get()) < 0) throw std::runtime_error("pocketsphinx could not end its utterance");
  if (ps_start_stream(decoder_.get()) < 0 || ps_start_utt(decoder_.get()) < 0)
    throw std::runtime_error("pocketsphinx could not start an utterance");
  in_utterance_ = true;
  const auto n = static_cast<std::size_t>(ceplen_);
  FeaturePath& f = *features_;
  const std::int64_t first = std::clamp(frame, f.kept_first, f.frames);
  std::vector<mfcc_t*> rows = rows_of(f.kept.data() + static_cast<std::size_t>(first - f.kept_first) * n,
                                      static_cast<std::size_t>(f.frames - first), ceplen_);
  search_rows(rows);
}

void PocketsphinxDecoder::keep_from(std::int64_t frame) {
  for (FeaturePath* path : {features_.get(), warped_.get()}) {
    if (!path) continue;
    // Dropped in large steps, so that the erasing costs little.
    const std::int64_t drop = std::min(frame, path->frames) - path->kept_first;
    if (drop < 400) continue;
    path->kept.erase(path->kept.begin(), path->kept.begin() + static_cast<std::ptrdiff_t>(drop * ceplen_));
    path->kept_first += drop;
  }
}

int PocketsphinxDecoder::frames_searched() const { return ps_get_n_frames(decoder_.get()); }

std::vector<PocketsphinxDecoder::Segment> PocketsphinxDecoder::best_path() const {
  std::vector<Segment> path;
  // ps_seg_next frees the iterator when it returns null, so the loop runs to the end.
  for (ps_seg_t* seg = ps_seg_iter(decoder_.get()); seg; seg = ps_seg_next(seg)) {
    Segment s;
    const char* phone = ps_seg_word(seg);
    s.phone = phone ? phone : "";
    ps_seg_frames(seg, &s.first_frame, &s.last_frame);
    path.push_back(std::move(s));
  }
  return path;
}

}  // namespace avspeech
