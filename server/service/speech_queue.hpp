#pragma once
// Speech into the engine, timelines out. A request's text (or a ready-made utterance: the
// calibration clicks) goes into the engine's queue within the queue's limit, to be heard as
// soon as its turn comes or at a given time; what the engine reports comes back by post to
// the network thread, where each timeline chunk is kept with its utterance and broadcast to
// the displays (before its audio can be heard: synthesis runs ahead of playback).
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <variant>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/log.hpp"
#include "common/speech_engine/audio/audio_sink.hpp"
#include "server/service/clients.hpp"
#include "server/service/reply.hpp"
#include "server/service/utterances.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech {

class SpeechQueue {
 public:
  // Speech whose text is still arriving: the voice and prosody now, the text in the stream.
  struct StreamWork {
    SpeechRequest settings;
    std::shared_ptr<TextStream> text;
  };
  // Work of another kind (audio from elsewhere), with the voice (and text) it uses, checked
  // as a Speak's before it is queued: the text when `has_text`, else the voice alone.
  struct TaskWork {
    std::shared_ptr<EngineTask> task;
    SpeechRequest settings;
    bool has_text = false;
  };
  // What the engine is asked to play: speech, a ready-made utterance, a stream, or a task.
  using Work = std::variant<SpeechRequest, std::shared_ptr<UtteranceSource>, StreamWork, TaskWork>;

  SpeechQueue(boost::asio::io_context& io, SpeechEngine& engine, AudioSink& sink, Utterances& utterances,
              Clients& clients, Logger& log, std::size_t max_queued_utterances);
  ~SpeechQueue();
  SpeechQueue(const SpeechQueue&) = delete;
  SpeechQueue& operator=(const SpeechQueue&) = delete;

  // Queues `work` for the client and request that `reply` answers; its first sample is heard
  // at `heard_at_ns` (server time), or when its turn comes. Checks, in this order, the start
  // time, the queue's limit (not for an interrupting request) and the request itself; only
  // then does an interrupting request stop what plays. On refusal it sends the Error through
  // `reply` and returns nothing; otherwise it returns what the Result should say.
  std::optional<v1::SpeakAccepted> enqueue(Reply& reply, Work work, bool interrupt,
                                           std::optional<std::int64_t> heard_at_ns);
  // Stop (or an interrupt): cancels everything synthesizing, queued or playing.
  void stop_all();
  // Stop naming one utterance: it alone is cancelled, wherever it is (synthesizing, queued,
  // playing); what plays or waits besides it goes on. false when it is unknown or over.
  bool stop(UtteranceId id);
  // Broadcasts the chunks waiting to go out, those the engine has handed over but the network
  // thread has not yet taken included. Called before a display is added (a joiner gets each
  // timeline whole, so what waits must reach the others first, not it twice) and before
  // anchors go out (a display has a sound's timeline before any anchor of the sound).
  void publish_pending();
  // The service is stopping: the engine's work is cancelled and the sink emptied.
  void shut_down();

  int sample_rate() const { return engine_.sample_rate(); }

 private:
  class EngineBridge;
  // The sink's DAC time for a first sample heard at `heard_at_ns`; sends the Error and returns
  // nothing when that is past or too far ahead.
  std::optional<ServerTime> start_dac(Reply& reply, std::int64_t heard_at_ns);
  // From the engine thread, by post.
  void on_timeline(UtteranceId id, const TimelineChunk& chunk);
  void publish_timeline(UtteranceId id);
  void on_synthesized(UtteranceId id, const SynthesisOutcome& outcome);

  boost::asio::io_context& io_;
  SpeechEngine& engine_;
  AudioSink& sink_;
  Utterances& utterances_;
  Clients& clients_;
  Logger& log_;
  std::size_t max_queued_;
  std::shared_ptr<EngineBridge> bridge_;
  // Timeline chunks received from the engine and not yet broadcast: a burst goes out as one.
  std::map<UtteranceId, TimelineChunk> unpublished_;
};

}  // namespace avspeech
