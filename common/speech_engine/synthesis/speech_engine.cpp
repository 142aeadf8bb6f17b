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
#include "common/speech_engine/synthesis/held_audio.hpp"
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
struct Placement {
  SampleIndex first_sample = 0;
  std::uint32_t first_code_point = 0;
  bool last = true;  // the call's final chunk is the utterance's
};
}  // namespace

class SpeechEngine::Synthesis final : public EngineChunkHandler {
 public:
  Synthesis(Job& job, PhonemeAligner& aligner, TimelineBuilder& builder, const SpectralEnvelope& envelope,
            ProsodyTracker* prosody, Placement placement = Placement{})
      : job_(job), aligner_(aligner), builder_(builder), held_(envelope), prosody_(prosody), placement_(placement) {
    if (prosody_) prosody_->restart();
  }

  bool on_chunk(const EngineChunk& chunk) override {
    held_.append(chunk.audio);
    if (prosody_) prosody_->add(chunk.audio);
    refined_.clear();
    aligner_.add(chunk, held_.produced(), &held_, refined_);
    // Released only as far as the prosody frames are measured: each chunk carries its own.
    const SampleIndex measured = prosody_ ? prosody_->ready_before() : std::numeric_limits<SampleIndex>::max();
    return deliver(builder_.add(refined_, aligner_.settled(), &held_, measured)) && !job_.cancelled.load();
  }

  bool finish() {
    const SampleIndex produced = held_.produced();
    if (prosody_) prosody_->finish(produced);
    refined_.clear();
    aligner_.finish(produced, &held_, refined_);
    return deliver(builder_.add(refined_, produced, &held_)) && deliver(builder_.finish(produced));
  }
  SampleIndex produced() const { return held_.produced(); }

 private:
  bool deliver(TimelineChunk chunk) {
    if (prosody_) chunk.prosody = prosody_->take_before(chunk.end);
    const bool has_items = !chunk.phonemes.empty() || !chunk.words.empty() || !chunk.sentences.empty() ||
                           !chunk.marks.empty();
    if (chunk.end == chunk.begin && !has_items && (!chunk.final || !placement_.last)) return true;
    job_.consumer->on_timeline(job_.id, placed(chunk));
    const std::span<const std::int16_t> audio = held_.before(chunk.end);
    const bool keep_going = audio.empty() || job_.consumer->on_audio(job_.id, audio, job_.cancelled);
    held_.release(chunk.end);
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
  HeldAudio held_;  // synthesized, not yet released
  ProsodyTracker* prosody_;  // none: no prosody track
  const Placement placement_;
  std::vector<EngineEvent> refined_;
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

UtteranceId SpeechEngine::enqueue_task(std::shared_ptr<EngineTask> task, std::shared_ptr<UtteranceConsumer> consumer) {
  auto job = std::make_shared<Job>();
  job->task = std::move(task);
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
    if (job.task) {
      EngineThreadTools task_tools{tools.library, mapping_, tools.envelope,
                                   tools.prosody ? &*tools.prosody : nullptr, sample_rate_, options_.buffer_ms};
      return job.task->run(task_tools, job.id, *job.consumer, job.cancelled);
    }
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
  PhonemeAligner aligner = phoneme_aligner_for(mapping_, voice.languages.empty() ? "" : voice.languages.front(), sample_rate_);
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
    PhonemeAligner aligner = phoneme_aligner_for(mapping_, language, sample_rate_);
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
