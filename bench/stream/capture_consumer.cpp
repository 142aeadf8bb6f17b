#include "bench/stream/capture_consumer.hpp"

#include <algorithm>

namespace avspeech::bench {

void CaptureConsumer::on_started(UtteranceId id, int sample_rate, const VoiceInfo&) {
  sample_rate_ = sample_rate;
  timeline_ = UtteranceTimeline(id, sample_rate);
}

void CaptureConsumer::on_timeline(UtteranceId, const TimelineChunk& chunk) {
  try {
    timeline_.append(chunk);
  } catch (const std::exception& e) {  // never throw into the engine
    if (timeline_error_.empty()) timeline_error_ = e.what();
  }
}

bool CaptureConsumer::on_audio(UtteranceId, std::span<const std::int16_t> audio, const std::atomic<bool>&) {
  const Clock::time_point now = Clock::now();
  if (heard_until_ && now > *heard_until_) {
    underruns_.push_back({static_cast<SampleIndex>(samples_.size()),
                          std::chrono::duration<double, std::milli>(now - *heard_until_).count()});
  }
  if (!first_heard_) first_heard_ = now;
  const Clock::time_point from = heard_until_ ? std::max(now, *heard_until_) : now;
  heard_until_ = from + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                            static_cast<double>(audio.size()) / sample_rate_));
  samples_.insert(samples_.end(), audio.begin(), audio.end());
  return true;
}

std::size_t CaptureConsumer::unplayed_samples() const {
  if (!heard_until_) return 0;
  const double left_s = std::chrono::duration<double>(*heard_until_ - Clock::now()).count();
  return left_s > 0 ? static_cast<std::size_t>(left_s * sample_rate_) : 0;
}

void CaptureConsumer::on_finished(UtteranceId, const SynthesisOutcome& outcome) {
  {
    std::lock_guard lock(mutex_);
    outcome_ = outcome;
    finished_ = true;
  }
  finished_cv_.notify_all();
}

void CaptureConsumer::wait() {
  std::unique_lock lock(mutex_);
  finished_cv_.wait(lock, [&] { return finished_; });
}

}  // namespace avspeech::bench
