#pragma once
// A TimelineListener that keeps every utterance's timeline and outcome, safe to read from
// another thread than the engine's.
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>

#include "common/speech_engine/playback/sink_writer.hpp"

namespace avspeech {

class TimelineStore final : public TimelineListener {
 public:
  void on_utterance_started(UtteranceId id, int sample_rate, const VoiceInfo& voice) override;
  void on_timeline(UtteranceId id, const TimelineChunk& chunk) override;
  void on_utterance_finished(UtteranceId id, const SynthesisOutcome& outcome) override;

  // Runs `f(const UtteranceTimeline&)` under the lock; false when the utterance is unknown.
  template <typename F>
  bool with_timeline(UtteranceId id, F&& f) const {
    std::lock_guard lock(mutex_);
    auto it = utterances_.find(id);
    if (it == utterances_.end()) return false;
    f(it->second.timeline);
    return true;
  }
  std::optional<SynthesisOutcome> outcome(UtteranceId id) const;
  // Waits until the utterance's synthesis has finished.
  SynthesisOutcome wait_finished(UtteranceId id) const;

 private:
  struct Entry {
    UtteranceTimeline timeline;
    std::optional<SynthesisOutcome> outcome;
  };
  Entry& entry(UtteranceId id, int sample_rate);

  mutable std::mutex mutex_;
  mutable std::condition_variable finished_;
  std::map<UtteranceId, Entry> utterances_;
};

}  // namespace avspeech
