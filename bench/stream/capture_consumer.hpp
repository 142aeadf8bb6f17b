#pragma once
// A consumer that keeps a whole utterance in memory (its samples and timeline) and plays it
// on an imagined DAC paced by the steady clock: each piece of audio is heard from when it
// arrives or when the audio before it ends, whichever is later. When the DAC had to wait
// (an underrun, the streamed text stalled), the listener heard silence that the samples do
// not hold; it is kept beside them, at the sample where it fell. The samples not yet heard
// are what the engine asks for to decide whether a stream's speech is running low, as it
// asks a real sink (whose queue is bounded; this one's is not: text faster than speech
// piles up here, which makes no difference to a decision that only asks "under 150 ms?").
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/timeline.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech::bench {

class CaptureConsumer final : public UtteranceConsumer {
 public:
  struct Underrun {
    SampleIndex at = 0;  // the first sample heard after it
    double ms = 0;
  };

  void on_started(UtteranceId id, int sample_rate, const VoiceInfo&) override;
  void on_timeline(UtteranceId, const TimelineChunk& chunk) override;
  bool on_audio(UtteranceId, std::span<const std::int16_t> audio, const std::atomic<bool>&) override;
  void on_finished(UtteranceId, const SynthesisOutcome& outcome) override;
  std::size_t unplayed_samples() const override;

  // Until on_finished; then everything below may be read on the caller's thread.
  void wait();
  const std::vector<std::int16_t>& samples() const { return samples_; }
  const UtteranceTimeline& timeline() const { return timeline_; }
  const std::vector<Underrun>& underruns() const { return underruns_; }
  const SynthesisOutcome& outcome() const { return outcome_; }
  const std::string& timeline_error() const { return timeline_error_; }
  // When its first sample was heard (none: it had no audio).
  std::optional<std::chrono::steady_clock::time_point> first_heard() const { return first_heard_; }

 private:
  using Clock = std::chrono::steady_clock;
  int sample_rate_ = 22050;
  std::vector<std::int16_t> samples_;
  UtteranceTimeline timeline_{0, 1};
  std::string timeline_error_;
  std::vector<Underrun> underruns_;
  std::optional<Clock::time_point> heard_until_;  // when the DAC runs out of what it was given
  std::optional<Clock::time_point> first_heard_;
  SynthesisOutcome outcome_;
  std::mutex mutex_;
  std::condition_variable finished_cv_;
  bool finished_ = false;
};

}  // namespace avspeech::bench
