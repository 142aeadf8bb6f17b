#include "client/display/speech_state.hpp"

#include "client/core/model_messages.hpp"

namespace avspeech {

void SpeechState::on_connecting() {
  std::lock_guard lock(mutex_);
  model_.on_connecting();
}

void SpeechState::on_connected() {
  std::lock_guard lock(mutex_);
  model_.on_connected();
}

void SpeechState::on_disconnected() {
  std::lock_guard lock(mutex_);
  model_.on_disconnected();
}

void SpeechState::add_clock_sample(const ClockSample& sample) {
  std::lock_guard lock(mutex_);
  model_.add_clock_sample(sample);
}

std::chrono::nanoseconds SpeechState::next_clock_interval() const {
  std::lock_guard lock(mutex_);
  return model_.next_clock_interval();
}

void SpeechState::on_message(const v1::Envelope& message) {
  if (!message.has_timeline()) {
    std::lock_guard lock(mutex_);
    apply(model_, message);
    return;
  }
  const auto t = timeline_of(message.timeline());  // decoded outside the lock
  if (!t) return;
  std::unique_lock lock(mutex_);
  auto begun = model_.begin_timeline(t->utterance, t->sample_rate, t->chunk);
  auto* extension = std::get_if<DisplayModel::Extension>(&begun);
  if (!extension) return;  // applied in place, or ignored by the rules
  lock.unlock();
  if (DisplayModel::build(*extension) != ChunkOutcome::extended) return;
  lock.lock();
  model_.finish_timeline(std::move(*extension));
}

SpeechView SpeechState::view(LocalTime local) const {
  std::lock_guard lock(mutex_);
  return model_.view(local);
}

}  // namespace avspeech
