#include "server/playback/click_track_writer.hpp"

#include <vector>

namespace avspeech {
namespace {
constexpr std::size_t kBlockSamples = 2048;  // generated and written at a time
}  // namespace

SpeechRequest ClickTrackWriter::placeholder_request() {
  SpeechRequest r;
  r.text = "click";
  return r;
}

void ClickTrackWriter::on_started(UtteranceId id, int sample_rate, const VoiceInfo& voice) {
  writer_.on_started(id, sample_rate, voice);
}

void ClickTrackWriter::on_timeline(UtteranceId, const TimelineChunk&) {}  // eSpeak NG's: not played

bool ClickTrackWriter::on_audio(UtteranceId id, std::span<const std::int16_t>, const std::atomic<bool>& cancelled) {
  writer_.on_timeline(id, track_.timeline());  // all of it, final, before any of its audio
  std::vector<std::int16_t> block(kBlockSamples);
  for (SampleIndex at = 0; at < track_.length(); at += static_cast<SampleIndex>(block.size())) {
    const auto n = static_cast<std::size_t>(std::min<SampleIndex>(track_.length() - at, kBlockSamples));
    track_.fill(at, std::span(block.data(), n));
    if (!writer_.on_audio(id, std::span<const std::int16_t>(block.data(), n), cancelled)) return false;
  }
  played_ = !cancelled;
  return false;  // the placeholder's own synthesis is not wanted
}

void ClickTrackWriter::on_finished(UtteranceId id, const SynthesisOutcome& engine_outcome) {
  using End = SynthesisOutcome::End;
  SynthesisOutcome outcome;
  if (played_) {
    outcome.samples = track_.length();
  } else if (engine_outcome.end == End::completed) {
    // The placeholder made no audio, so there was never a moment to play the track.
    outcome.end = End::failed;
    outcome.error = "the calibration track found no turn to play";
  } else {
    outcome.end = engine_outcome.end;
    outcome.error = engine_outcome.error;
  }
  writer_.on_finished(id, outcome);
}

}  // namespace avspeech
