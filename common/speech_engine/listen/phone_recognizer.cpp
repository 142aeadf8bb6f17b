#include "common/speech_engine/listen/phone_recognizer.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "common/data_files.hpp"
#include "common/speech_engine/listen/pcm_decoder.hpp"
#include "common/speech_engine/listen/phone_table.hpp"
#include "common/speech_engine/listen/pitch_vote.hpp"
#include "common/speech_engine/listen/pocketsphinx_decoder.hpp"

// How it works. The audio, converted to the model's 16 kHz, goes to PocketSphinx's phone loop as
// it arrives (its features normalized by a running mean of the speech so far, see
// PocketsphinxDecoder::MeanNormalization). At fixed points of the audio (every update_ms, however
// the pieces come, so the same audio always gives the same events) the recognizer reads the
// decoder's best path: the allphone search backtraces from its newest frame, which works
// mid-utterance. The frames more than the hold behind the newest frame searched become final,
// each with the phone the path gives it then, as IPA (silence where the signal has been far under
// its peak for longer than a stop's closure; a bilabial already in the silence just before it,
// where the lips shut), and an event marks each change, placed between the centres of its
// frame's window and the one before. A later reading that disagrees about final frames changes
// nothing there: it only decides the frames after them. Since each reading backtraces the whole
// utterance, a long one is restarted at a final pause (or, failing one, anywhere), fed again
// the features from the first frame not final.

namespace avspeech {
namespace phone_recognition {

struct Tunables {
  double hold_ms = 0;
  double update_ms = 0;
  std::vector<std::pair<std::string, std::string>> decoder_options;
  std::vector<std::pair<std::string, std::string>> model_phones;
  std::vector<std::pair<std::string, double>> phone_bonus;
  double quiet_below_peak_db = 0;
  double quiet_min_ms = 0;
  double least_peak_db = 0;
  double restart_after_ms = 0;
  double restart_pause_ms = 0;
  double restart_max_ms = 0;
  double mean_prior_ms = 0;       // cepstral_mean: see PocketsphinxDecoder::MeanNormalization
  double mean_window_ms = 0;
  double mean_speech_within = 0;
  double lead_ms = 0;                 // how long the lips close before a bilabial after silence
  std::vector<std::string> lead_phones;
  double warp = 1;                    // vocal_tract: the warp for a high voice (1: none)
  double warp_above_hz = 0;
  double warp_voiced_ms = 0;
  double warp_decide_within_ms = 0;
};

}  // namespace phone_recognition

class PhoneRecognizer::Data {
 public:
  phone_recognition::Tunables tunables;
  PhoneTable table;
};

namespace {

using phone_recognition::Tunables;

constexpr const char* kDefaultModelDir = "/usr/share/pocketsphinx/model/en-us";

double number(const nlohmann::json& object, const char* key, double low, double high, const std::string& file) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number())
    throw std::runtime_error(file + ": " + key + " is missing or not a number");
  const double v = it->get<double>();
  if (!(v >= low && v <= high)) throw std::runtime_error(file + ": " + key + " is out of range");
  return v;
}

const nlohmann::json& object(const nlohmann::json& j, const char* key, const std::string& file) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_object()) throw std::runtime_error(file + ": " + key + " must be an object");
  return *it;
}

std::vector<std::pair<std::string, std::string>> strings(const nlohmann::json& j, const std::string& file) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [key, value] : j.items()) {
    if (!value.is_string()) throw std::runtime_error(file + ": " + key + " must be a string");
    out.emplace_back(key, value.get<std::string>());
  }
  return out;
}

Tunables load_tunables(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error("phone recognition: cannot read " + file);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(file + ": " + e.what());
  }
  Tunables t;
  t.hold_ms = number(j, "hold_ms", 10, 2000, file);
  t.update_ms = number(j, "update_ms", 10, 1000, file);
  t.decoder_options = strings(object(j, "decoder", file), file);
  for (const auto& [name, value] : t.decoder_options)
    if (name.empty() || name[0] != '-') throw std::runtime_error(file + ": decoder option " + name + " must start with -");
  t.model_phones = strings(object(j, "model_phones", file), file);
  const nlohmann::json& bonus = object(j, "phone_bonus_log10", file);
  for (const auto& [phone, value] : bonus.items()) t.phone_bonus.emplace_back(phone, number(bonus, phone.c_str(), -5, 5, file));
  const nlohmann::json& quiet = object(j, "quiet", file);
  t.quiet_below_peak_db = number(quiet, "below_peak_db", 1, 120, file);
  t.quiet_min_ms = number(quiet, "min_ms", 10, 5000, file);
  t.least_peak_db = number(quiet, "least_peak_db", -120, 0, file);
  const nlohmann::json& restart = object(j, "restart", file);
  t.restart_after_ms = number(restart, "after_ms", 1000, 600000, file);
  t.restart_pause_ms = number(restart, "pause_ms", 30, 5000, file);
  t.restart_max_ms = number(restart, "max_ms", t.restart_after_ms, 600000, file);
  const nlohmann::json& mean = object(j, "cepstral_mean", file);
  t.mean_prior_ms = number(mean, "prior_ms", 10, 600000, file);
  t.mean_window_ms = number(mean, "window_ms", t.mean_prior_ms, 600000, file);
  t.mean_speech_within = number(mean, "speech_within", 0, 1000, file);
  const nlohmann::json& lead = object(j, "lips_close_before", file);
  t.lead_ms = number(lead, "ms", 0, 500, file);
  const auto phones = lead.find("phones");
  if (phones == lead.end() || !phones->is_array()) throw std::runtime_error(file + ": lips_close_before.phones must be a list");
  for (const auto& phone : *phones) {
    if (!phone.is_string()) throw std::runtime_error(file + ": lips_close_before.phones lists strings");
    t.lead_phones.push_back(phone.get<std::string>());
  }
  const nlohmann::json& tract = object(j, "vocal_tract", file);
  t.warp = number(tract, "warp", 1, 2, file);
  t.warp_above_hz = number(tract, "above_hz", 50, 1000, file);
  t.warp_voiced_ms = number(tract, "voiced_ms", 10, 5000, file);
  t.warp_decide_within_ms = number(tract, "decide_within_ms", t.warp_voiced_ms, 600000, file);
  return t;
}

void require_model(const std::filesystem::path& model_dir) {
  if (!std::filesystem::exists(model_dir / "en-us" / "mdef") || !std::filesystem::exists(model_dir / "en-us-phone.lm.bin"))
    throw std::runtime_error("phone recognition: no PocketSphinx en-us model in " + model_dir.string() +
                             " (Debian's pocketsphinx-en-us)");
}

std::vector<std::string> decoder_arguments(const std::filesystem::path& model_dir, const Tunables& t) {
  require_model(model_dir);
  std::vector<std::string> args{"-hmm", (model_dir / "en-us").string()};
  for (const auto& [name, value] : t.decoder_options) {
    args.push_back(name);
    args.push_back(value);
  }
  return args;
}

EngineEvent phoneme_event(SampleIndex at, std::string ipa) {
  EngineEvent e{};
  e.type = EngineEvent::Type::phoneme;
  e.sample = at;
  e.name = std::move(ipa);
  return e;
}

int frames_of_ms(double ms, int frame_rate) { return std::max(1, static_cast<int>(std::lround(ms * frame_rate / 1000.0))); }

}  // namespace

// The decoder a recognizer's tunables and model call for: how to make it, and the key a pool
// keeps such decoders under (everything it is made from).
struct DecoderRecipe {
  std::vector<std::string> arguments;
  PocketsphinxDecoder::PhoneLoop loop;
  PocketsphinxDecoder::MeanNormalization normalization;

  DecoderRecipe(const std::filesystem::path& model_dir, const Tunables& t)
      : arguments(decoder_arguments(model_dir, t)), loop{model_dir / "en-us-phone.lm.bin", t.phone_bonus},
        normalization{t.mean_prior_ms, t.mean_window_ms, t.mean_speech_within} {}
  std::string key() const {
    std::ostringstream out;
    for (const auto& a : arguments) out << a << '\n';
    out << loop.language_model.string() << '\n';
    for (const auto& [phone, bonus] : loop.log10_bonus) out << phone << '=' << bonus << '\n';
    out << normalization.prior_ms << ' ' << normalization.window_ms << ' ' << normalization.speech_within << '\n';
    return out.str();
  }
  DecoderPool::Make make() const {
    return [arguments = arguments, loop = loop, normalization = normalization] {
      return std::make_unique<PocketsphinxDecoder>(arguments, loop, normalization);
    };
  }
};

// The decoder of one recognizer: borrowed from a pool and given back when the recognizer goes.
class LentDecoder {
 public:
  LentDecoder(std::shared_ptr<DecoderPool> pool, const DecoderRecipe& recipe)
      : pool_(std::move(pool)), key_(pool_ ? recipe.key() : std::string()),
        decoder_(pool_ ? pool_->borrow(key_, recipe.make()) : recipe.make()()) {}
  ~LentDecoder() {
    if (!pool_) return;
    try {
      decoder_->end();
      pool_->give_back(key_, std::move(decoder_));
    } catch (const std::exception&) {
      // (a decoder that cannot end its utterance is not given back: it is freed)
    }
  }
  LentDecoder(const LentDecoder&) = delete;
  LentDecoder& operator=(const LentDecoder&) = delete;
  PocketsphinxDecoder& operator*() const { return *decoder_; }

 private:
  std::shared_ptr<DecoderPool> pool_;
  std::string key_;
  std::unique_ptr<PocketsphinxDecoder> decoder_;
};

struct PhoneRecognizer::State {
  State(const Options& options, std::shared_ptr<const Data> data_in, const std::filesystem::path& model_dir)
      : rate(options.sample_rate), data(std::move(data_in)), tunables(data->tunables), table(data->table),
        lent(options.decoders, DecoderRecipe(model_dir, tunables)), decoder(*lent),
        converter(options.sample_rate, decoder.sample_rate()),
        samples_per_frame(decoder.sample_rate() / decoder.frame_rate()),
        boundary_offset(std::max(0, (decoder.window_samples() - samples_per_frame) / 2)),
        hold_frames(options.hold > 0 ? std::max<std::int64_t>(1, (options.hold * decoder.frame_rate() + rate - 1) / rate)
                                     : frames_of_ms(tunables.hold_ms, decoder.frame_rate())),
        update_frames(frames_of_ms(tunables.update_ms, decoder.frame_rate())),
        quiet_min_frames(frames_of_ms(tunables.quiet_min_ms, decoder.frame_rate())),
        lead_frames(tunables.lead_ms > 0 ? frames_of_ms(tunables.lead_ms, decoder.frame_rate()) : 0),
        restart_after_frames(frames_of_ms(tunables.restart_after_ms, decoder.frame_rate())),
        restart_pause_frames(frames_of_ms(tunables.restart_pause_ms, decoder.frame_rate())),
        restart_max_frames(frames_of_ms(tunables.restart_max_ms, decoder.frame_rate())),
        next_read(static_cast<std::int64_t>(update_frames) * samples_per_frame), peak_db(tunables.least_peak_db) {
    for (const auto& phone : tunables.lead_phones)
      if (const auto ipa = table.ipa(phone); ipa && !ipa->empty()) lead_ipa.push_back(*ipa);
    decoder.start();
    if (tunables.warp > 1) {
      decoder.offer_warp(tunables.warp);
      warp_vote.emplace(decoder.sample_rate(), tunables.warp_voiced_ms);
    }
  }

  // Frame (10 ms at the model's rate, counted from the first sample added) -> the input sample
  // where a phone starting at it starts.
  SampleIndex sample_of(std::int64_t frame) const {
    return (frame * samples_per_frame + boundary_offset) * rate / decoder.sample_rate();
  }

  void add(std::span<const std::int16_t> audio, bool last);
  void measure(std::span<const std::int16_t> audio16);
  void close_frame();
  void update();
  void read_path();
  void commit(std::int64_t horizon);
  std::string label_at(std::int64_t frame, std::size_t& segment) const;
  std::string shown_at(std::int64_t frame, std::size_t& segment) const;
  bool in_quiet_run(std::int64_t frame) const;
  bool silent_at(std::int64_t frame) const;
  void maybe_restart();
  bool settle_warp();
  void restart_here(bool mid_speech);
  void emit(SampleIndex at, const std::string& ipa);
  void trim();

  const int rate;
  const std::shared_ptr<const Data> data;
  const Tunables& tunables;
  const PhoneTable& table;  // with the tunables' model_phones
  std::vector<std::string> lead_ipa;  // lips_close_before's phones as IPA
  LentDecoder lent;
  PocketsphinxDecoder& decoder;
  RateConverter converter;
  const int samples_per_frame;
  // Where, in model-rate samples after a frame's first sample, a phone that starts at the frame
  // is taken to start: half-way between the centres of its window and the one before (7.8 ms
  // for en-us). Frame f's features describe a 25.6 ms window centred 12.8 ms after f's start,
  // so the frame's first sample is early. Bench kal (data/speech/phone-recognition.json's note):
  // 75.9 % of frames rather than 75.1 % so (10 ms later 76.0 %, 20 ms 73.4 %); against
  // festival's own boundaries, which are early, the test's paragraph lost 1.3 points.
  const int boundary_offset;
  const std::int64_t hold_frames;
  const int update_frames, quiet_min_frames, lead_frames, restart_after_frames, restart_pause_frames, restart_max_frames;

  std::vector<float> in_float, out_float;  // scratch for the converter
  std::vector<std::int16_t> converted;     // scratch
  std::int64_t audio_total = 0;  // model-rate samples so far
  std::int64_t next_read;        // where the best path is read next, in model-rate samples

  // Each frame's loudness class: quiet when it is far under the loudest frame heard so far.
  std::vector<std::uint8_t> quiet;  // frames from quiet_base on
  std::int64_t quiet_base = 0;
  double frame_energy = 0;
  int frame_fill = 0;
  double peak_db;

  std::int64_t utterance_start = 0;  // the frame the decoder's frame 0 is
  bool forced_restart = false;       // the utterance began mid-speech: its leading SIL is not silence
  std::string label_before_utterance;
  int searched_at_read = 0;
  std::vector<PocketsphinxDecoder::Segment> path;  // the best path at the last reading

  std::int64_t committed = 0;  // frames before this are final
  std::optional<std::string> last_label;
  std::int64_t rest_run = 0;   // final frames of silence in a row, up to `committed`

  // While it is undecided whether the voice is high (its features then warped, vocal_tract).
  std::optional<PitchVote> warp_vote;
  bool warp_taken = false;

  std::vector<EngineEvent> pending;  // final, not yet taken
  SampleIndex last_taken = -1;
  std::string last_taken_label;
  SampleIndex skip = 0;
  bool event_at_skip_due = false;  // skip_to() went past the final frames: an event at `skip` is owed
  SampleIndex end = -1;            // set by finish()
};

void PhoneRecognizer::State::add(std::span<const std::int16_t> input, bool last) {
  in_float.resize(input.size());
  for (std::size_t i = 0; i < input.size(); ++i) in_float[i] = static_cast<float>(input[i]) / 32768.0f;
  out_float.clear();
  converter.convert(in_float, last, out_float);
  converted.resize(out_float.size());
  for (std::size_t i = 0; i < out_float.size(); ++i)
    converted[i] = static_cast<std::int16_t>(std::lround(std::clamp(out_float[i], -1.0f, 32767.0f / 32768.0f) * 32768.0f));
  // The best path is read at fixed points of the audio (every update_ms), whatever the pieces it
  // comes in: the same audio always gives the same events.
  std::span<const std::int16_t> rest(converted);
  while (!rest.empty()) {
    // (The converter's tail at the end goes in whole: the final reading follows in finish().)
    const std::size_t to_read = last ? rest.size() : static_cast<std::size_t>(next_read - audio_total);
    const auto piece = rest.first(std::min(to_read, rest.size()));
    rest = rest.subspan(piece.size());
    measure(piece);
    if (warp_vote) warp_vote->add(piece);
    audio_total += static_cast<std::int64_t>(piece.size());
    decoder.process(piece);
    if (audio_total == next_read && !last) {
      next_read += static_cast<std::int64_t>(update_frames) * samples_per_frame;
      update();
    }
  }
  if (last && frame_fill > 0) close_frame();
}

void PhoneRecognizer::State::close_frame() {
  const double db = 10 * std::log10(frame_energy / std::max(1, frame_fill) + 1e-12);
  peak_db = std::max(peak_db, db);
  quiet.push_back(db < peak_db - tunables.quiet_below_peak_db ? 1 : 0);
  frame_energy = 0;
  frame_fill = 0;
}

void PhoneRecognizer::State::measure(std::span<const std::int16_t> audio16) {
  for (const std::int16_t s : audio16) {
    const double x = s / 32768.0;
    frame_energy += x * x;
    if (++frame_fill == samples_per_frame) close_frame();
  }
}

void PhoneRecognizer::State::update() {
  read_path();
  commit(utterance_start + searched_at_read - hold_frames);
  if (!settle_warp()) maybe_restart();
  trim();
}

// Once the voice's pitch is known: a high voice is searched from the first frame not final on
// in the warped features (the decoder has made them beside the others from the start), a low
// one drops them. Decided at the fixed points of update(), so the same audio gives the same
// events whatever pieces it comes in. True when the search restarted.
bool PhoneRecognizer::State::settle_warp() {
  if (!warp_vote) return false;
  const bool in_time = audio_total * 1000 < static_cast<std::int64_t>(tunables.warp_decide_within_ms * decoder.sample_rate());
  if (!warp_vote->decided() && in_time) return false;
  const bool high = warp_vote->decided() && warp_vote->median_hz() > tunables.warp_above_hz;
  warp_vote.reset();
  if (!high) {
    decoder.drop_warp();
    return false;
  }
  restart_here(true);
  decoder.take_warp(committed);
  warp_taken = true;
  return true;
}

void PhoneRecognizer::State::read_path() {
  searched_at_read = decoder.frames_searched();
  path = decoder.best_path();
}

std::string PhoneRecognizer::State::label_at(std::int64_t frame, std::size_t& segment) const {
  const std::int64_t local = frame - utterance_start;
  while (segment < path.size() && path[segment].last_frame < local) ++segment;
  if (segment >= path.size() || path[segment].first_frame > local) return last_label.value_or("");
  const auto& s = path[segment];
  if (forced_restart && segment == 0 && s.phone == "SIL") return label_before_utterance;
  // A phone the table does not know is taken as silence: the face rests rather than guesses.
  return table.ipa(s.phone).value_or("");
}

// The phone shown at a frame: the best path's, silence in a quiet run, and before a bilabial
// that follows silence the bilabial already (lips_close_before: the lips shut before the sound
// starts; the frames looked at are all searched, the lead being shorter than the hold).
std::string PhoneRecognizer::State::shown_at(std::int64_t frame, std::size_t& segment) const {
  std::string label = in_quiet_run(frame) ? std::string() : label_at(frame, segment);
  if (!label.empty() || lead_frames == 0) return label;
  std::size_t ahead = segment;
  for (std::int64_t next = frame + 1; next <= frame + lead_frames; ++next) {
    if (in_quiet_run(next)) continue;
    const std::string coming = label_at(next, ahead);
    if (coming.empty()) continue;
    return std::find(lead_ipa.begin(), lead_ipa.end(), coming) != lead_ipa.end() ? coming : label;
  }
  return label;
}

bool PhoneRecognizer::State::in_quiet_run(std::int64_t frame) const {
  const auto is_quiet = [&](std::int64_t f) {
    return f >= quiet_base && f - quiet_base < static_cast<std::int64_t>(quiet.size()) && quiet[static_cast<std::size_t>(f - quiet_base)];
  };
  if (!is_quiet(frame)) return false;
  std::int64_t first = frame, next = frame + 1;
  while (first > quiet_base && is_quiet(first - 1) && next - first < quiet_min_frames) --first;
  while (is_quiet(next) && next - first < quiet_min_frames) ++next;
  // A run still open at the newest frame and short so far is not silence (yet): with a hold
  // longer than the run's minimum that is so only at the end of the audio.
  return next - first >= quiet_min_frames;
}

void PhoneRecognizer::State::emit(SampleIndex at, const std::string& ipa) { pending.push_back(phoneme_event(at, ipa)); }

void PhoneRecognizer::State::commit(std::int64_t horizon) {
  std::size_t segment = 0;
  for (std::int64_t frame = committed; frame < horizon; ++frame) {
    const std::string label = shown_at(frame, segment);
    const SampleIndex at = sample_of(frame);
    if (event_at_skip_due) {
      // The caller filled in everything before `skip`: the phone sounding there starts at it.
      if (sample_of(frame + 1) > skip) {
        emit(std::max(at, skip), label);
        event_at_skip_due = false;
      }
    } else if (!last_label || label != *last_label) {
      if (at >= skip) emit(at, label);
    }
    last_label = label;
    rest_run = label.empty() ? rest_run + 1 : 0;
  }
  committed = std::max(committed, horizon);
}

bool PhoneRecognizer::State::silent_at(std::int64_t frame) const {
  const std::int64_t local = frame - utterance_start;
  for (const auto& s : path)
    if (s.first_frame <= local && local <= s.last_frame) return s.phone == "SIL";
  return false;
}

void PhoneRecognizer::State::maybe_restart() {
  const std::int64_t length = committed - utterance_start;
  const bool at_pause = length >= restart_after_frames && rest_run >= restart_pause_frames && silent_at(committed);
  if (!at_pause && length < restart_max_frames) return;
  restart_here(!at_pause);
  // Fed again from the first frame not final: the same features as before.
  decoder.restart_at(committed);
}

// A new utterance of the search from the first frame not final (the decoder's part is the
// caller's); `mid_speech`: its leading silence stands for the phone before it.
void PhoneRecognizer::State::restart_here(bool mid_speech) {
  forced_restart = mid_speech;
  label_before_utterance = last_label.value_or("");
  utterance_start = committed;
  path.clear();
  searched_at_read = 0;
}

void PhoneRecognizer::State::trim() {
  decoder.keep_from(committed);  // a restart starts there
  const std::int64_t keep_frames = committed - quiet_min_frames;  // a run reaching back before the final frames
  if (keep_frames - quiet_base > 400) {
    const std::int64_t drop = std::min<std::int64_t>(keep_frames - quiet_base, static_cast<std::int64_t>(quiet.size()));
    quiet.erase(quiet.begin(), quiet.begin() + drop);
    quiet_base += drop;
  }
}

namespace {
std::filesystem::path model_dir_of(const PhoneRecognizer::Options& o) {
  return o.model_dir.empty() ? std::filesystem::path(kDefaultModelDir) : o.model_dir;
}
std::shared_ptr<const PhoneRecognizer::Data> data_of(const PhoneRecognizer::Options& o) {
  return o.data ? o.data : PhoneRecognizer::load_data();
}
}  // namespace

std::shared_ptr<const PhoneRecognizer::Data> PhoneRecognizer::load_data_files(const std::filesystem::path& tunables,
                                                                              const std::filesystem::path& phone_table) {
  Data data{load_tunables(tunables), PhoneTable::load(phone_table)};
  for (const auto& [phone, ipa] : data.tunables.model_phones) data.table.set(phone, ipa);
  return std::make_shared<const Data>(std::move(data));
}

std::shared_ptr<const PhoneRecognizer::Data> PhoneRecognizer::load_data(const std::filesystem::path& data_dir) {
  return load_data_files(find_data_file("speech/phone-recognition.json", data_dir),
                         find_data_file("visemes/arpabet-ipa.json", data_dir));
}

PhoneRecognizer::PhoneRecognizer(Options options) {
  if (options.sample_rate <= 0) throw std::invalid_argument("PhoneRecognizer: no sample rate");
  state_ = std::make_unique<State>(options, data_of(options), model_dir_of(options));
}

PhoneRecognizer::~PhoneRecognizer() = default;

void PhoneRecognizer::prepare(const Options& options) {
  if (!options.decoders) return;
  const DecoderRecipe recipe(model_dir_of(options), data_of(options)->tunables);
  options.decoders->prepare(recipe.key(), recipe.make());
}

void PhoneRecognizer::add(std::span<const std::int16_t> audio) {
  if (state_->end >= 0 || audio.empty()) return;
  state_->add(audio, false);
}

void PhoneRecognizer::take(std::vector<EngineEvent>& out) {
  State& s = *state_;
  for (auto& e : s.pending) {
    s.last_taken = e.sample;
    s.last_taken_label = e.name;
    out.push_back(std::move(e));
  }
  s.pending.clear();
}

SampleIndex PhoneRecognizer::settled() const {
  const State& s = *state_;
  if (s.end >= 0) return s.end;
  return std::max(s.skip, s.sample_of(s.committed));
}

void PhoneRecognizer::skip_to(SampleIndex until) {
  State& s = *state_;
  if (until <= s.skip || s.end >= 0) return;
  s.skip = until;
  if (until <= s.last_taken) return;  // what was handed out already lies past it
  if (until >= s.sample_of(s.committed)) {
    // Past the final frames: the commit that reaches `until` starts the phone there at it.
    s.pending.clear();
    s.event_at_skip_due = true;
    return;
  }
  // Inside the final frames: the phone in force at `until` is the last final event at or before
  // it (every final frame lies after an event).
  std::string in_force = s.last_taken >= 0 ? s.last_taken_label : s.last_label.value_or("");
  for (const auto& e : s.pending)
    if (e.sample <= until) in_force = e.name;
  std::erase_if(s.pending, [&](const EngineEvent& e) { return e.sample < until; });
  if (s.pending.empty() || s.pending.front().sample != until)
    s.pending.insert(s.pending.begin(), phoneme_event(until, in_force));
}

bool PhoneRecognizer::warped() const { return state_->warp_taken; }

void PhoneRecognizer::finish(SampleIndex end) {
  State& s = *state_;
  if (s.end >= 0) return;
  s.add({}, true);
  s.decoder.end();
  s.path = s.decoder.best_path();
  const std::int64_t frames = static_cast<std::int64_t>(s.quiet_base + static_cast<std::int64_t>(s.quiet.size()));
  s.commit(std::max(frames, s.committed));
  s.end = std::max(end, s.skip);
  std::erase_if(s.pending, [&](const EngineEvent& e) { return e.sample >= end; });
}

}  // namespace avspeech
