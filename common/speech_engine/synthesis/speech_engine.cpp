#include "common/speech_engine/synthesis/speech_engine.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <cstdlib>
#include <future>
#include <stdexcept>
#include <unordered_map>

#include "common/utf8.hpp"
#include "common/speech_engine/synthesis/espeak_library.hpp"
#include "common/speech_engine/synthesis/phoneme_aligner.hpp"
#include "common/speech_engine/synthesis/spectral_envelope.hpp"
#include "common/speech_engine/synthesis/timeline_builder.hpp"
#include "common/speech_engine/synthesis/voice_lookup.hpp"

namespace avspeech {

// One synthesis call: moves the library's events to where the sound changes (the aligner),
// builds the final timeline from them, and hands audio to the consumer only once the
// timeline covering it has been handed over. The aligner and the builder both say how far
// their output is final; audio past the earlier of the two is held back.
namespace {
// Where a synthesis call's output lies in its utterance: a streamed utterance is several
// calls, each counting its samples and text from 0.
PhonemeAligner aligner_for(const VisemeMapping& mapping, const std::string& language, int sample_rate) {
  const BoundaryTunables& rules = mapping.boundaries();
  const PhonemeAligner::Rules aligner_rules{ms_to_samples(rules.rise_window_ms, sample_rate), rules.rise_margin_db,
                                            ms_to_samples(rules.bilabial_min_closure_ms, sample_rate),
                                            rules.approach_margin_db, ms_to_samples(rules.liquid_min_ms, sample_rate)};
  return PhonemeAligner(aligner_rules, [&mapping, language](const std::string& ipa) {
    return !ipa.empty() && mapping.map(ipa, language).kind == MappedPhoneme::Kind::dropped;
  });
}

struct Placement {
  SampleIndex first_sample = 0;
  std::uint32_t first_code_point = 0;
  bool last = true;  // the call's final chunk is the utterance's
};
}  // namespace

class SpeechEngine::Synthesis final : public EngineChunkHandler, public SynthesizedAudio {
 public:
  Synthesis(Job& job, PhonemeAligner& aligner, TimelineBuilder& builder, const SpectralEnvelope& envelope,
            ProsodyTracker* prosody, Placement placement = Placement{})
      : job_(job), aligner_(aligner), builder_(builder), envelope_(envelope), prosody_(prosody), placement_(placement) {
    if (prosody_) prosody_->restart();
  }

  bool on_chunk(const EngineChunk& chunk) override {
    held_.insert(held_.end(), chunk.audio.begin(), chunk.audio.end());
    produced_ += static_cast<SampleIndex>(chunk.audio.size());
    if (prosody_) prosody_->add(chunk.audio);
    refined_.clear();
    aligner_.add(chunk, produced_, this, refined_);
    // Released only as far as the prosody frames are measured: each chunk carries its own.
    const SampleIndex measured = prosody_ ? prosody_->ready_before() : std::numeric_limits<SampleIndex>::max();
    return deliver(builder_.add(refined_, aligner_.settled(), this, measured)) && !job_.cancelled.load();
  }

  SampleIndex trailing_silence_start(SampleIndex from, SampleIndex to) const override {
    constexpr int kSilent = 64;  // about -54 dBFS: eSpeak NG's silences are digital zeros
    from = std::max(from, released_);
    to = std::min(to, produced_);
    SampleIndex start = to;
    while (start > from && std::abs(held_[static_cast<std::size_t>(start - 1 - released_)]) <= kSilent) --start;
    return start;
  }

  SampleIndex rise_start(SampleIndex from, SampleIndex to, SampleIndex window, double margin_db) const override {
    from = std::max(from, released_);
    to = std::min(to, produced_);
    if (to - from < 2) return std::max(to, from);
    const SampleIndex step = std::max<SampleIndex>(1, window / 10);
    const std::vector<double> level = levels(from, to, window, step);
    const double lowest = *std::min_element(level.begin(), level.end());
    if (level.back() - lowest <= 2 * margin_db) return to;
    for (std::size_t i = level.size(); i-- > 0;)
      if (level[i] <= lowest + margin_db) return std::min(to, from + static_cast<SampleIndex>(i) * step);
    return from;
  }

  SampleIndex loudest(SampleIndex from, SampleIndex to, SampleIndex window) const override {
    from = std::max(from, released_);
    to = std::min(to, produced_);
    if (to - from < 2) return from;
    const SampleIndex step = std::max<SampleIndex>(1, window / 10);
    const std::vector<double> level = levels(from, to, window, step);
    const auto top = std::max_element(level.begin(), level.end());
    return std::min(to, from + static_cast<SampleIndex>(top - level.begin()) * step);
  }

  SampleIndex approach_start(SampleIndex from, SampleIndex to, SampleIndex target, double margin_db) const override {
    const SampleIndex requested = to;
    const auto window = static_cast<SampleIndex>(envelope_.window());
    // Window starts whose window lies in the held audio; a point's window is centred on it.
    const SampleIndex lowest = released_, highest = produced_ - window;
    if (highest < lowest) return requested;
    const SampleIndex step = std::max<SampleIndex>(1, window / 10);
    const SampleIndex first = std::max(from - window / 2, lowest), last = std::min(to - window / 2, highest);
    if (last - first < 2 * step) return requested;
    // Shapes averaged over +-kSmoothing steps (about one pitch period of a low voice): a
    // window shorter than a period sees part of one, and its shape flickers with the pulses.
    constexpr SampleIndex kSmoothing = 4;
    // Each window's shape once: neighbouring points share all but one of their windows (the
    // DFTs are the aligner's largest cost, several times the synthesis in a sanitizer build).
    std::unordered_map<SampleIndex, SpectralEnvelope::Shape> shapes;
    const auto shape_at = [&](SampleIndex s) -> const SpectralEnvelope::Shape& {
      auto [it, added] = shapes.try_emplace(s);
      if (added) it->second = envelope_.at(held_, static_cast<std::size_t>(s - released_));
      return it->second;
    };
    const auto smoothed = [&](SampleIndex start) {
      SpectralEnvelope::Shape sum;
      int count = 0;
      for (SampleIndex j = -kSmoothing; j <= kSmoothing; ++j) {
        const SampleIndex s = start + j * step;
        if (s < lowest || s > highest) continue;
        const SpectralEnvelope::Shape& shape = shape_at(s);
        if (sum.empty()) sum.assign(shape.size(), 0.0);
        for (std::size_t b = 0; b < shape.size(); ++b) sum[b] += shape[b];
        ++count;
      }
      for (double& v : sum) v /= count;
      return sum;
    };
    const SpectralEnvelope::Shape goal = smoothed(std::clamp(target - window / 2, lowest, highest));
    std::vector<double> distance;
    for (SampleIndex s = first; s <= last; s += step) distance.push_back(SpectralEnvelope::distance_db(smoothed(s), goal));
    const double farthest = *std::max_element(distance.begin(), distance.end());
    if (farthest - distance.back() <= 2 * margin_db) return requested;
    for (std::size_t i = distance.size(); i-- > 0;)
      if (distance[i] >= farthest - margin_db) return std::min(requested, first + window / 2 + static_cast<SampleIndex>(i) * step);
    return requested;
  }

  bool finish() {
    if (prosody_) prosody_->finish(produced_);
    refined_.clear();
    aligner_.finish(produced_, this, refined_);
    return deliver(builder_.add(refined_, produced_, this)) && deliver(builder_.finish(produced_));
  }
  SampleIndex produced() const { return produced_; }

 private:
  // The level (level_db) at from, from + step, ..., to, of held samples (from >= released_,
  // to <= produced_).
  std::vector<double> levels(SampleIndex from, SampleIndex to, SampleIndex window, SampleIndex step) const {
    // The windows overlap tenfold: one running sum of the pre-emphasized squares over the
    // whole span gives each window's energy at once (summed window by window, this was the
    // engine's largest cost of its own: 1.1 % of its CPU in a profile, eSpeak NG 90 %).
    const SampleIndex first = std::max(released_ + 1, from - window / 2);
    const SampleIndex last = std::min(produced_, to + window / 2);
    // In integers (20 x[i] - 19 x[i-1] is 20 times the pre-emphasized sample, exactly): an
    // integer running sum has no floating-point add's latency to wait for at every sample.
    std::vector<std::int64_t> energy(1, 0);
    energy.reserve(static_cast<std::size_t>(std::max<SampleIndex>(0, last - first)) + 1);
    for (SampleIndex i = first; i < last; ++i) {
      const std::int64_t x = 20 * std::int64_t{held_[static_cast<std::size_t>(i - released_)]} -
                             19 * std::int64_t{held_[static_cast<std::size_t>(i - 1 - released_)]};
      energy.push_back(energy.back() + x * x);
    }
    std::vector<double> level;
    for (SampleIndex t = from; t <= to; t += step) level.push_back(level_db(energy, t, window, first, last));
    return level;
  }

  // The level (dB of the mean square) of the held samples within window/2 of t, after a
  // first-order pre-emphasis (x[i] - 0.95 x[i-1]): a nasal's murmur and a voice bar sound
  // mostly below 400 Hz, the vowel after them in its formants, so the opening shows as soon
  // as the formants grow rather than once the whole level has. `energy`: the running sum of
  // 400 times those squares from sample `first` (energy[0] = 0) up to `last`.
  static double level_db(const std::vector<std::int64_t>& energy, SampleIndex t, SampleIndex window, SampleIndex first,
                         SampleIndex last) {
    const SampleIndex lo = std::max(first, t - window / 2), hi = std::min(last, t + window / 2);
    if (hi <= lo) return 0;
    const double sum =
        static_cast<double>(energy[static_cast<std::size_t>(hi - first)] - energy[static_cast<std::size_t>(lo - first)]) /
        400.0;  // (20 x)^2 = 400 x^2
    return 10 * std::log10(sum / static_cast<double>(hi - lo) + 1.0);
  }

  bool deliver(TimelineChunk chunk) {
    if (prosody_) chunk.prosody = prosody_->take_before(chunk.end);
    const bool has_items = !chunk.phonemes.empty() || !chunk.words.empty() || !chunk.sentences.empty() ||
                           !chunk.marks.empty();
    if (chunk.end == chunk.begin && !has_items && (!chunk.final || !placement_.last)) return true;
    job_.consumer->on_timeline(job_.id, placed(chunk));
    const auto count = static_cast<std::size_t>(chunk.end - released_);
    const std::span<const std::int16_t> audio(held_.data(), std::min(count, held_.size()));
    const bool keep_going = audio.empty() || job_.consumer->on_audio(job_.id, audio, job_.cancelled);
    held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(audio.size()));
    released_ = chunk.end;
    return keep_going;
  }

  TimelineChunk placed(const TimelineChunk& chunk) const {
    TimelineChunk out = chunk;
    out.final = chunk.final && placement_.last;
    const SampleIndex d = placement_.first_sample;
    if (d == 0 && placement_.first_code_point == 0) return out;
    out.begin += d;
    out.end += d;
    for (auto& p : out.phonemes) p.start += d;
    for (auto& v : out.visemes) v.start += d;
    for (auto& w : out.words) {
      w.start += d;
      w.text_begin += placement_.first_code_point;
    }
    for (auto& s : out.sentences) {
      s.start += d;
      s.text_begin += placement_.first_code_point;
    }
    for (auto& m : out.marks) m.position += d;
    for (auto& f : out.prosody) f.position += d;
    return out;
  }

  Job& job_;
  PhonemeAligner& aligner_;
  TimelineBuilder& builder_;
  const SpectralEnvelope& envelope_;
  ProsodyTracker* prosody_;  // none: no prosody track
  const Placement placement_;
  std::vector<EngineEvent> refined_;
  std::vector<std::int16_t> held_;  // synthesized samples from `released_` on
  SampleIndex released_ = 0;
  SampleIndex produced_ = 0;
};

SpeechEngine::SpeechEngine(const VisemeMapping& mapping, Options options)
    : mapping_(mapping), options_(std::move(options)) {
  std::promise<void> ready;
  auto started = ready.get_future();
  thread_ = std::thread([this, &ready] { run(ready); });
  try {
    started.get();
  } catch (...) {
    thread_.join();
    throw;
  }
}

SpeechEngine::~SpeechEngine() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& job : queue_) job->cancelled = true;
    if (running_) running_->cancelled = true;
  }
  wake_.notify_all();
  thread_.join();
}

void SpeechEngine::check(const SpeechRequest& request) const {
  if (request.text.empty()) throw std::invalid_argument("text is empty");
  check_settings(request);
  if (request.text.size() > options_.limits.max_text_bytes)
    throw std::invalid_argument("text is " + std::to_string(request.text.size()) + " bytes; the limit is " +
                                std::to_string(options_.limits.max_text_bytes));
  if (auto bad = utf8::first_invalid_byte(request.text))
    throw std::invalid_argument("text is not valid UTF-8 (byte " + std::to_string(*bad) + ")");
  if (request.text.find('\0') != std::string::npos) throw std::invalid_argument("text contains a NUL byte");
}

void SpeechEngine::check_settings(const SpeechRequest& request) const {
  if (!request.voice.empty() && !find_voice(voices_, request.voice))
    throw std::invalid_argument("unknown voice \"" + request.voice + "\"");
  if (request.pitch < 0 || request.pitch > 100) throw std::invalid_argument("pitch must be 0..100");
  if (request.volume < 0 || request.volume > 200) throw std::invalid_argument("volume must be 0..200");
  if (request.rate_wpm <= 0) throw std::invalid_argument("rate must be positive");
  if (request.pitch_range < 0 || request.pitch_range > 100) throw std::invalid_argument("pitch range must be 0..100");
  if (request.punctuation_characters.size() > SpeechLimits::kMaxPunctuationBytes)
    throw std::invalid_argument("punctuation characters are " + std::to_string(request.punctuation_characters.size()) +
                                " bytes; the limit is " + std::to_string(SpeechLimits::kMaxPunctuationBytes));
  if (utf8::first_invalid_byte(request.punctuation_characters))
    throw std::invalid_argument("punctuation characters are not valid UTF-8");
}

UtteranceId SpeechEngine::submit(SpeechRequest request, std::shared_ptr<UtteranceConsumer> consumer) {
  check(request);
  return enqueue(std::move(request), std::move(consumer));
}

UtteranceId SpeechEngine::enqueue(SpeechRequest request, std::shared_ptr<UtteranceConsumer> consumer) {
  auto job = std::make_shared<Job>();
  job->request = std::move(request);
  job->consumer = std::move(consumer);
  return push(std::move(job));
}

UtteranceId SpeechEngine::enqueue_stream(SpeechRequest settings, std::shared_ptr<TextStream> text,
                                         std::shared_ptr<UtteranceConsumer> consumer) {
  settings.text.clear();
  settings.ssml = text->ssml();
  auto job = std::make_shared<Job>();
  job->request = std::move(settings);
  job->stream = std::move(text);
  job->consumer = std::move(consumer);
  return push(std::move(job));
}

UtteranceId SpeechEngine::enqueue_generated(std::shared_ptr<UtteranceSource> source,
                                            std::shared_ptr<UtteranceConsumer> consumer) {
  if (source->sample_rate() != sample_rate_)
    throw std::invalid_argument("a generated utterance at " + std::to_string(source->sample_rate()) +
                                " Hz; the engine plays " + std::to_string(sample_rate_) + " Hz");
  auto job = std::make_shared<Job>();
  job->source = std::move(source);
  job->consumer = std::move(consumer);
  return push(std::move(job));
}

UtteranceId SpeechEngine::push(std::shared_ptr<Job> job) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw std::runtime_error("speech engine is shutting down");
    job->id = next_id_++;
    queue_.push_back(job);
  }
  wake_.notify_one();
  return job->id;
}

void SpeechEngine::cancel(UtteranceId id) {
  std::lock_guard lock(mutex_);
  if (running_ && running_->id == id) running_->cancelled = true;
  for (auto& job : queue_)
    if (job->id == id) job->cancelled = true;
}

void SpeechEngine::cancel_all() {
  std::lock_guard lock(mutex_);
  if (running_) running_->cancelled = true;
  for (auto& job : queue_) job->cancelled = true;
}

std::size_t SpeechEngine::pending() const {
  std::lock_guard lock(mutex_);
  return queue_.size() + (running_ ? 1 : 0);
}

// What the engine thread works with, made once for all its utterances: planning the
// analyses' FFTs for each utterance took a tenth of a millisecond before its first sound.
struct SpeechEngine::Tools {
  EspeakLibrary library;
  SpectralEnvelope envelope;
  std::optional<ProsodyTracker> prosody;  // none: no prosody track

  Tools(const SpeechEngine::Options& options, const VisemeMapping& mapping)
      : library(options.buffer_ms, options.espeak_data),
        envelope(library.sample_rate(),
                 static_cast<std::size_t>(ms_to_samples(mapping.boundaries().rise_window_ms, library.sample_rate()))) {
    if (options.prosody) prosody.emplace(*options.prosody, library.sample_rate());
  }
};

void SpeechEngine::run(std::promise<void>& ready) {
  std::unique_ptr<Tools> tools;
  try {
    tools = std::make_unique<Tools>(options_, mapping_);
    sample_rate_ = tools->library.sample_rate();
    voices_ = tools->library.voices();
  } catch (...) {
    ready.set_exception(std::current_exception());
    return;
  }
  ready.set_value();

  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, nothing left to report
      job = queue_.front();
      queue_.pop_front();
      running_ = job;
    }
    const SynthesisOutcome outcome = perform(*tools, *job);
    if (job->stream) job->stream->end();
    {
      std::lock_guard lock(mutex_);
      running_.reset();
    }
    job->consumer->on_finished(job->id, outcome);
  }
}

SynthesisOutcome SpeechEngine::perform(Tools& tools, Job& job) {
  SynthesisOutcome outcome;
  if (job.cancelled) {
    outcome.end = SynthesisOutcome::End::cancelled;
    return outcome;
  }
  try {
    if (job.source) return play_generated(job);
    return job.stream ? speak_stream(tools, job) : speak(tools, job);
  } catch (const std::exception& e) {
    outcome.end = SynthesisOutcome::End::failed;
    outcome.error = e.what();
  }
  return outcome;
}

SynthesisOutcome SpeechEngine::speak(Tools& tools, Job& job) {
  SynthesisOutcome outcome;
  EspeakLibrary& library = tools.library;
  const VoiceInfo& voice = library.configure(job.request);
  TimelineBuilder builder(mapping_, voice.languages.empty() ? "" : voice.languages.front(), job.request.text,
                          job.request.ssml, sample_rate_);
  PhonemeAligner aligner = aligner_for(mapping_, voice.languages.empty() ? "" : voice.languages.front(), sample_rate_);
  job.consumer->on_started(job.id, sample_rate_, voice);
  Synthesis synthesis(job, aligner, builder, tools.envelope, tools.prosody ? &*tools.prosody : nullptr);
  const bool completed = library.synthesize(job.request.text, job.request.ssml, synthesis) && synthesis.finish();
  outcome.end = completed ? SynthesisOutcome::End::completed : SynthesisOutcome::End::cancelled;
  outcome.samples = synthesis.produced();
  outcome.unmapped = builder.unmapped();
  outcome.unaligned = aligner.unpaired_events();
  return outcome;
}

SynthesisOutcome SpeechEngine::speak_stream(Tools& tools, Job& job) {
  SynthesisOutcome outcome;
  EspeakLibrary& library = tools.library;
  const VoiceInfo voice = library.configure(job.request);
  const std::string language = voice.languages.empty() ? "" : voice.languages.front();
  job.consumer->on_started(job.id, sample_rate_, voice);
  const auto unplayed = [&]() -> TextStream::Clock::duration {
    return samples_to_duration(static_cast<SampleIndex>(job.consumer->unplayed_samples()), sample_rate_);
  };
  std::uint32_t phonemes = 0;
  for (;;) {
    std::optional<TextStream::Piece> piece = job.stream->next_piece(job.cancelled, unplayed);
    if (!piece) break;
    // Each piece is its own call, so that its audio, events and phoneme starts agree (an
    // SSML <voice> in an earlier piece may have left another voice selected).
    library.configure(job.request);
    TimelineBuilder builder(mapping_, language, piece->text, job.request.ssml, sample_rate_, phonemes);
    PhonemeAligner aligner = aligner_for(mapping_, language, sample_rate_);
    Synthesis synthesis(job, aligner, builder, tools.envelope, tools.prosody ? &*tools.prosody : nullptr,
                        Placement{outcome.samples, piece->first_code_point, piece->last});
    const bool completed = library.synthesize(piece->text, job.request.ssml, synthesis) && synthesis.finish();
    outcome.samples += synthesis.produced();
    job.stream->spoken(piece->text.size(), samples_to_duration(synthesis.produced(), sample_rate_));
    phonemes = builder.phoneme_count();
    for (const auto& p : builder.unmapped())
      if (std::find(outcome.unmapped.begin(), outcome.unmapped.end(), p) == outcome.unmapped.end())
        outcome.unmapped.push_back(p);
    outcome.unaligned += aligner.unpaired_events();
    if (!completed) {
      outcome.end = SynthesisOutcome::End::cancelled;
      return outcome;
    }
    if (piece->last) return outcome;
  }
  if (job.cancelled) {
    outcome.end = SynthesisOutcome::End::cancelled;
    return outcome;
  }
  // The stream closed after its last piece was spoken: the timeline ends where that piece did.
  TimelineChunk end;
  end.begin = end.end = outcome.samples;
  end.final = true;
  job.consumer->on_timeline(job.id, end);
  return outcome;
}

SynthesisOutcome SpeechEngine::play_generated(Job& job) {
  UtteranceSource& source = *job.source;
  const int rate = source.sample_rate();
  job.consumer->on_started(job.id, rate, VoiceInfo{});
  // Handed over in pieces as long as eSpeak NG's, so that a cancel is noticed as quickly.
  const SampleIndex piece_samples = std::max<SampleIndex>(1, ms_to_samples(options_.buffer_ms, rate));
  std::vector<std::int16_t> piece(static_cast<std::size_t>(piece_samples));
  SynthesisOutcome outcome;
  outcome.end = SynthesisOutcome::End::cancelled;
  for (bool last = false; !last;) {
    if (job.cancelled) return outcome;
    const TimelineChunk chunk = source.next_timeline();
    if (chunk.begin != outcome.samples || chunk.end < chunk.begin)
      throw std::logic_error("a generated timeline chunk [" + std::to_string(chunk.begin) + ", " +
                             std::to_string(chunk.end) + ") does not follow sample " + std::to_string(outcome.samples));
    last = chunk.final;
    job.consumer->on_timeline(job.id, chunk);
    while (outcome.samples < chunk.end) {
      const auto n = static_cast<std::size_t>(std::min(chunk.end - outcome.samples, piece_samples));
      const std::span<std::int16_t> audio(piece.data(), n);
      source.fill(outcome.samples, audio);
      if (job.cancelled || !job.consumer->on_audio(job.id, audio, job.cancelled)) return outcome;
      outcome.samples += static_cast<SampleIndex>(n);
    }
  }
  outcome.end = SynthesisOutcome::End::completed;
  return outcome;
}

}  // namespace avspeech
