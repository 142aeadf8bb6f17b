#pragma once
// Connects the speech engine to an audio sink for one utterance: passes each timeline chunk
// on to a listener, then writes the chunk's audio into the sink, waiting for room when the
// sink is full (the engine thread waits; the audio callback never does).
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>

#include "common/speech_engine/audio/audio_sink.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech {

// Hears about utterances on the engine's thread; must not block for long.
class TimelineListener {
 public:
  virtual ~TimelineListener() = default;
  virtual void on_utterance_started(UtteranceId, int /*sample_rate*/, const VoiceInfo&) {}
  virtual void on_timeline(UtteranceId, const TimelineChunk&) = 0;
  virtual void on_utterance_finished(UtteranceId, const SynthesisOutcome&) = 0;
};

class SinkWriter final : public UtteranceConsumer {
 public:
  // `start_dac`: the utterance's first sample plays at this DAC time, not before.
  SinkWriter(AudioSink& sink, std::shared_ptr<TimelineListener> listener,
             std::optional<ServerTime> start_dac = std::nullopt,
             std::chrono::milliseconds poll = std::chrono::milliseconds(2))
      : sink_(sink), listener_(std::move(listener)), start_dac_(start_dac), poll_(poll) {}

  void on_started(UtteranceId id, int sample_rate, const VoiceInfo& voice) override;
  void on_timeline(UtteranceId id, const TimelineChunk& chunk) override;
  bool on_audio(UtteranceId id, std::span<const std::int16_t> samples, const std::atomic<bool>& cancelled) override;
  void on_finished(UtteranceId id, const SynthesisOutcome& outcome) override;
  // The sink plays one utterance at a time: what it holds unplayed is this one's.
  std::size_t unplayed_samples() const override { return begun_ ? sink_.queued() : 0; }

 private:
  AudioSink& sink_;
  std::shared_ptr<TimelineListener> listener_;
  std::optional<ServerTime> start_dac_;
  std::chrono::milliseconds poll_;
  bool begun_ = false;
};

}  // namespace avspeech
