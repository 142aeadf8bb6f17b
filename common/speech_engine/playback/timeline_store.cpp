#include "common/speech_engine/playback/timeline_store.hpp"

namespace avspeech {

TimelineStore::Entry& TimelineStore::entry(UtteranceId id, int sample_rate) {
  auto it = utterances_.find(id);
  if (it == utterances_.end()) it = utterances_.emplace(id, Entry{UtteranceTimeline(id, sample_rate), {}}).first;
  return it->second;
}

void TimelineStore::on_utterance_started(UtteranceId id, int sample_rate, const VoiceInfo&) {
  std::lock_guard lock(mutex_);
  entry(id, sample_rate);
}

void TimelineStore::on_timeline(UtteranceId id, const TimelineChunk& chunk) {
  std::lock_guard lock(mutex_);
  auto it = utterances_.find(id);
  if (it != utterances_.end()) it->second.timeline.append(chunk);
}

void TimelineStore::on_utterance_finished(UtteranceId id, const SynthesisOutcome& outcome) {
  {
    std::lock_guard lock(mutex_);
    entry(id, 1).outcome = outcome;  // an utterance cancelled before it started has no timeline yet
  }
  finished_.notify_all();
}

std::optional<SynthesisOutcome> TimelineStore::outcome(UtteranceId id) const {
  std::lock_guard lock(mutex_);
  auto it = utterances_.find(id);
  return it == utterances_.end() ? std::nullopt : it->second.outcome;
}

SynthesisOutcome TimelineStore::wait_finished(UtteranceId id) const {
  std::unique_lock lock(mutex_);
  finished_.wait(lock, [&] {
    auto it = utterances_.find(id);
    return it != utterances_.end() && it->second.outcome.has_value();
  });
  return *utterances_.at(id).outcome;
}

}  // namespace avspeech
