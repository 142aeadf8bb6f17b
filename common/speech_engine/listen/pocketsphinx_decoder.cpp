#include "common/speech_engine/listen/pocketsphinx_decoder.hpp"

#include <pocketsphinx.h>
#include <sphinxbase/cmn.h>
#include <sphinxbase/err.h>
#include <sphinxbase/feat.h>
#include <sphinxbase/ngram_model.h>

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace avspeech {

static_assert(std::is_same_v<mfcc_t, float>, "sphinxbase built with fixed-point features");

void PocketsphinxDecoder::ConfigDeleter::operator()(cmd_ln_s* config) const { cmd_ln_free_r(config); }
void PocketsphinxDecoder::DecoderDeleter::operator()(ps_decoder_s* decoder) const { ps_free(decoder); }
void PocketsphinxDecoder::ModelDeleter::operator()(ngram_model_s* model) const { ngram_model_free(model); }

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

std::string joined(const std::vector<std::string>& arguments) {
  std::string text;
  for (const auto& a : arguments) text += (text.empty() ? "" : " ") + a;
  return text;
}

}  // namespace

PocketsphinxDecoder::PocketsphinxDecoder(std::vector<std::string> arguments, std::optional<PhoneLoop> phone_loop) {
  // Before parsing: the parser itself logs the whole configuration.
  err_set_logfp(nullptr);
  // The parser copies the values it keeps, so the strings need only outlive this call.
  std::vector<char*> argv;
  argv.reserve(arguments.size());
  for (auto& a : arguments) argv.push_back(a.data());
  config_.reset(cmd_ln_parse_r(nullptr, ps_args(), static_cast<int32>(argv.size()), argv.data(), TRUE));
  if (!config_) throw std::runtime_error("pocketsphinx refused its options: " + joined(arguments));
  decoder_.reset(ps_init(config_.get()));
  if (!decoder_) throw std::runtime_error("pocketsphinx could not load its model (" + joined(arguments) + ")");
  if (phone_loop) use_phone_loop(*phone_loop);
  sample_rate_ = static_cast<int>(cmd_ln_float_r(config_.get(), "-samprate"));
  frame_rate_ = static_cast<int>(cmd_ln_int_r(config_.get(), "-frate"));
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

void PocketsphinxDecoder::start() {
  if (in_utterance_) end();
  // A new stream as well as a new utterance: otherwise the segments' frames count on from the
  // previous utterance's (ps_seg_frames adds the stream's offset).
  if (ps_start_stream(decoder_.get()) < 0 || ps_start_utt(decoder_.get()) < 0)
    throw std::runtime_error("pocketsphinx could not start an utterance");
  in_utterance_ = true;
}

void PocketsphinxDecoder::process(std::span<const std::int16_t> audio) {
  if (!in_utterance_) throw std::logic_error("PocketsphinxDecoder::process outside an utterance");
  if (audio.empty()) return;
  if (ps_process_raw(decoder_.get(), audio.data(), audio.size(), FALSE, FALSE) < 0)
    throw std::runtime_error("pocketsphinx failed to decode audio");
}

void PocketsphinxDecoder::end() {
  if (!in_utterance_) return;
  in_utterance_ = false;
  if (ps_end_utt(decoder_.get()) < 0) throw std::runtime_error("pocketsphinx could not end its utterance");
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
