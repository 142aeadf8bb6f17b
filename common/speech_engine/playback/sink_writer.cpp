#include "common/speech_engine/playback/sink_writer.hpp"

#include <thread>

namespace avspeech {

void SinkWriter::on_started(UtteranceId id, int sample_rate, const VoiceInfo& voice) {
  listener_->on_utterance_started(id, sample_rate, voice);
}

void SinkWriter::on_timeline(UtteranceId id, const TimelineChunk& chunk) { listener_->on_timeline(id, chunk); }

bool SinkWriter::on_audio(UtteranceId id, std::span<const std::int16_t> samples, const std::atomic<bool>& cancelled) {
  while (!begun_) {
    begun_ = sink_.begin_utterance(id, start_dac_);
    if (!begun_) {
      if (cancelled) return false;
      std::this_thread::sleep_for(poll_);
    }
  }
  for (std::size_t written = 0; written < samples.size();) {
    written += sink_.write(samples.subspan(written));
    if (written == samples.size()) break;
    if (cancelled) return false;
    std::this_thread::sleep_for(poll_);
  }
  return true;
}

void SinkWriter::on_finished(UtteranceId id, const SynthesisOutcome& outcome) {
  if (begun_) {
    // A cancelled utterance may still have samples queued: they must not be heard.
    if (outcome.end != SynthesisOutcome::End::completed) sink_.flush();
    while (!sink_.end_utterance(id)) std::this_thread::sleep_for(poll_);
  }
  listener_->on_utterance_finished(id, outcome);
}

}  // namespace avspeech
