#pragma once
// Plays a ClickTrack as an utterance of the speech engine's queue, so that calibration
// clicks take their turn with speech, get an utterance id, anchors and events, and are
// cancelled by stop and interrupt like speech. The engine only knows how to run eSpeak NG
// jobs: this consumer is queued with a placeholder request, ignores what eSpeak NG makes
// of it, and at the first audio it is offered plays the click track instead (through a
// SinkWriter, as speech), then ends the synthesis.
#include <memory>

#include "server/playback/click_track.hpp"
#include "server/playback/sink_writer.hpp"

namespace avspeech {

class ClickTrackWriter final : public UtteranceConsumer {
 public:
  ClickTrackWriter(ClickTrack track, AudioSink& sink, std::shared_ptr<TimelineListener> listener)
      : track_(std::move(track)), writer_(sink, std::move(listener)) {}

  // What to queue in the engine for it: short, valid for every voice, never heard.
  static SpeechRequest placeholder_request();

  void on_started(UtteranceId id, int sample_rate, const VoiceInfo& voice) override;
  void on_timeline(UtteranceId id, const TimelineChunk& chunk) override;
  bool on_audio(UtteranceId id, std::span<const std::int16_t> samples, const std::atomic<bool>& cancelled) override;
  void on_finished(UtteranceId id, const SynthesisOutcome& outcome) override;

 private:
  ClickTrack track_;
  SinkWriter writer_;
  bool played_ = false;
};

}  // namespace avspeech
