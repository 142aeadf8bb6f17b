#pragma once
// The speech engine: one thread that owns eSpeak NG and turns queued requests into audio
// and timeline chunks, incrementally. It also plays ready-made utterances (calibration
// clicks) in the same queue. Callers on other threads only queue and cancel.
#include <atomic>
#include <optional>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "common/timeline.hpp"
#include "common/viseme_mapping.hpp"
#include "common/speech_engine/synthesis/prosody_tracker.hpp"
#include "common/speech_engine/synthesis/speech_request.hpp"
#include "common/speech_engine/stream/text_stream.hpp"

namespace avspeech {

class EspeakLibrary;
class SpectralEnvelope;

struct SynthesisOutcome {
  enum class End { completed, cancelled, failed };
  End end = End::completed;
  std::string error;                    // for failed
  SampleIndex samples = 0;              // audio produced
  std::vector<std::string> unmapped;    // phonemes the viseme mapping did not know
  // Sounding phoneme events left where eSpeak NG put them: no synthesizer start to pair them with
  // (the output hooks lost count, or a start and an event did not pair in order).
  std::uint64_t unaligned = 0;
  // What the server should tell about how it went, though it went (the lips of audio from
  // elsewhere followed its loudness alone for a while, its transcript did not match).
  std::vector<std::string> notes;
};

// Receives one utterance, on the engine's thread, in order: started, then timeline and
// audio chunks (each timeline chunk before the audio it describes), then finished.
class UtteranceConsumer {
 public:
  virtual ~UtteranceConsumer() = default;
  virtual void on_started(UtteranceId, int /*sample_rate*/, const VoiceInfo&) {}
  virtual void on_timeline(UtteranceId, const TimelineChunk&) = 0;
  // Return false to stop synthesis of this utterance (it then ends as cancelled). A
  // consumer that waits (for room in a sink) should give up once `cancelled` is set.
  virtual bool on_audio(UtteranceId, std::span<const std::int16_t>, const std::atomic<bool>& cancelled) = 0;
  virtual void on_finished(UtteranceId, const SynthesisOutcome&) = 0;
  // Samples handed over and not yet played: a streamed utterance takes a clause (rather
  // than wait for its sentence to end) only when its sound is about to run out.
  virtual std::size_t unplayed_samples() const { return 0; }
};

// A ready-made utterance, played by the engine in place of synthesis so that it takes its
// turn in the queue like speech. Asked on the engine's thread only, in this order: the next
// timeline chunk, then the audio that chunk covers in pieces, until a chunk is final.
class UtteranceSource {
 public:
  virtual ~UtteranceSource() = default;
  virtual int sample_rate() const = 0;
  // The chunk after the previous one (the first begins at sample 0); the last is final.
  virtual TimelineChunk next_timeline() = 0;
  // Samples [from, from + out.size()), all within chunks already handed over.
  virtual void fill(SampleIndex from, std::span<std::int16_t> out) = 0;
};

// What work run on the engine's thread may use there: the library (whose thread it is) and
// the analyses made once for all utterances.
struct EngineThreadTools {
  EspeakLibrary& library;
  const VisemeMapping& mapping;
  const SpectralEnvelope& envelope;
  ProsodyTracker* prosody;  // none: the timelines carry no prosody track
  int sample_rate;          // the engine's, which is the sink's
  int buffer_ms;            // how long a piece of audio the engine hands over at a time
};

// Work other than speech that takes its turn in the queue and plays like speech: audio from
// elsewhere (common/speech_engine/listen/). Runs on the engine's thread and reports to the
// consumer as synthesis does (on_started, then each timeline chunk before the audio it covers);
// the engine then calls on_finished with what run() returns. It must notice `cancelled` within
// a few milliseconds, also while it waits.
class EngineTask {
 public:
  virtual ~EngineTask() = default;
  virtual SynthesisOutcome run(EngineThreadTools& tools, UtteranceId id, UtteranceConsumer& consumer,
                               const std::atomic<bool>& cancelled) = 0;
};

class SpeechEngine {
 public:
  struct Options {
    int buffer_ms = 50;
    std::filesystem::path espeak_data;  // empty = the system's
    SpeechLimits limits;
    // None: the timelines carry no prosody track (the engine bench measures the engine's
    // cost apart from the pitch detection's).
    std::optional<ProsodySettings> prosody = shipped_prosody_settings();
  };

  // Starts the engine thread and waits until eSpeak NG is ready; throws if it cannot start.
  SpeechEngine(const VisemeMapping& mapping, Options options);
  ~SpeechEngine();
  SpeechEngine(const SpeechEngine&) = delete;
  SpeechEngine& operator=(const SpeechEngine&) = delete;

  int sample_rate() const { return sample_rate_; }
  const std::vector<VoiceInfo>& voices() const { return voices_; }

  // Checks the request (throws std::invalid_argument with a readable reason: empty or
  // over-long text, invalid UTF-8, unknown voice, pitch or volume out of range), then
  // queues it. Returns the utterance's id.
  UtteranceId submit(SpeechRequest request, std::shared_ptr<UtteranceConsumer> consumer);
  // The two halves of submit(), for callers that must act between them (an interrupting
  // request stops what plays only once it is known to be valid): check, then enqueue a
  // request that passed check().
  void check(const SpeechRequest& request) const;
  UtteranceId enqueue(SpeechRequest request, std::shared_ptr<UtteranceConsumer> consumer);
  // check() without the text: the voice and the prosody of a stream, whose text comes later.
  void check_settings(const SpeechRequest& settings) const;
  // Queues a streamed utterance: `settings` (voice, prosody; its text is ignored) for the
  // text that arrives in `text`, spoken piece by piece as one utterance: one on_started, one
  // continuous timeline whose word offsets count from the start of the whole streamed text,
  // one on_finished. When its turn comes it waits for text as long as the stream is open.
  UtteranceId enqueue_stream(SpeechRequest settings, std::shared_ptr<TextStream> text,
                             std::shared_ptr<UtteranceConsumer> consumer);
  // Queues a ready-made utterance: no eSpeak NG call; the consumer gets the same calls as
  // for speech (on_started with an empty VoiceInfo), from the source's timeline and audio.
  // Throws std::invalid_argument when its sample rate is not the engine's (the sink's).
  UtteranceId enqueue_generated(std::shared_ptr<UtteranceSource> source, std::shared_ptr<UtteranceConsumer> consumer);
  // Queues work of another kind (EngineTask).
  UtteranceId enqueue_task(std::shared_ptr<EngineTask> task, std::shared_ptr<UtteranceConsumer> consumer);

  // Cancels a queued or running utterance; it ends with End::cancelled. Unknown ids are ignored.
  void cancel(UtteranceId id);
  void cancel_all();

  // Number of utterances queued or running.
  std::size_t pending() const;

 private:
  struct Job {
    UtteranceId id;
    SpeechRequest request;
    std::shared_ptr<UtteranceSource> source;  // set for a ready-made utterance
    std::shared_ptr<TextStream> stream;       // set for a streamed one
    std::shared_ptr<EngineTask> task;         // set for other work
    std::shared_ptr<UtteranceConsumer> consumer;
    std::atomic<bool> cancelled{false};
  };
  class Synthesis;
  struct Tools;

  UtteranceId push(std::shared_ptr<Job> job);
  void run(std::promise<void>& ready);
  SynthesisOutcome perform(Tools& tools, Job& job);
  SynthesisOutcome speak(Tools& tools, Job& job);
  SynthesisOutcome speak_stream(Tools& tools, Job& job);
  SynthesisOutcome play_generated(Job& job);

  const VisemeMapping& mapping_;
  Options options_;
  int sample_rate_ = 0;
  std::vector<VoiceInfo> voices_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::shared_ptr<Job> running_;
  bool stopping_ = false;
  UtteranceId next_id_ = 1;
  std::thread thread_;
};

}  // namespace avspeech
