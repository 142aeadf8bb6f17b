#include "client/display/speech_state.hpp"

#include "common/anchor_proto.hpp"
#include "common/timeline_proto.hpp"

namespace avspeech {

void SpeechState::on_connecting() {
  std::lock_guard lock(mutex_);
  connection_ = ConnectionState::connecting;
}

void SpeechState::on_connected(const v1::Welcome&) {
  std::lock_guard lock(mutex_);
  connection_ = ConnectionState::connected;
  // A (re)started server has new utterances and a new audio clock: forget the old ones.
  anchors_.clear();
  timelines_.clear();
}

void SpeechState::on_disconnected() {
  std::lock_guard lock(mutex_);
  connection_ = ConnectionState::disconnected;
  anchors_.clear();  // nothing is heard from a server we cannot hear from: the face rests
}

void SpeechState::add_clock_sample(const ClockSample& sample) {
  std::lock_guard lock(mutex_);
  clock_.add(sample);
}

std::chrono::nanoseconds SpeechState::next_clock_interval() const {
  std::lock_guard lock(mutex_);
  return clock_.next_interval();
}

void SpeechState::on_message(const v1::Envelope& message) {
  if (message.has_timeline()) return on_timeline(message.timeline());
  std::lock_guard lock(mutex_);
  if (message.has_anchor()) {
    anchors_.add(from_proto(message.anchor()));
  } else if (message.has_expression()) {
    expression_.emotion = message.expression().emotion();
    expression_.intensity = std::min(message.expression().intensity_percent(), 100u) / 100.0;
  }
}

namespace {
// False for a chunk that does not continue what we have (a missed one): we keep what we have.
bool append_to(UtteranceTimeline& timeline, const TimelineChunk& chunk) {
  try {
    timeline.append(chunk);
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  }
}
}  // namespace

// Only the network thread writes timelines, so it reads them without the lock; it takes the
// lock to change what the frame loop can see, and copies a lent timeline outside it.
void SpeechState::on_timeline(const v1::TimelineChunk& message) {
  const TimelineChunk chunk = from_proto(message);
  const UtteranceId id = message.utterance();
  std::shared_ptr<Lent> lent;
  {
    std::lock_guard lock(mutex_);
    auto it = timelines_.find(id);
    if (it == timelines_.end() || message.begin() == 0) {
      // New, or everything so far again (as a late joiner gets it): start afresh.
      if (message.sample_rate() <= 0) return;
      it = timelines_.insert_or_assign(id, std::make_shared<Lent>(UtteranceTimeline(id, message.sample_rate()))).first;
      while (timelines_.size() > kept_utterances_) timelines_.erase(timelines_.begin());
      it = timelines_.find(id);
      if (it == timelines_.end()) return;
    }
    if (it->second->views.load(std::memory_order_acquire) == 0) {
      append_to(it->second->timeline, chunk);
      return;
    }
    lent = it->second;
  }
  auto copy = std::make_shared<Lent>(lent->timeline);
  if (!append_to(copy->timeline, chunk)) return;
  std::lock_guard lock(mutex_);
  if (auto it = timelines_.find(id); it != timelines_.end() && it->second == lent) it->second = std::move(copy);
}

std::shared_ptr<const UtteranceTimeline> SpeechState::lend(const std::shared_ptr<Lent>& lent) {
  lent->views.fetch_add(1, std::memory_order_relaxed);  // under the lock, as every append
  // The handle keeps `lent` alive, even once a copy has replaced it or it is forgotten.
  return {&lent->timeline, [lent](const UtteranceTimeline*) { lent->views.fetch_sub(1, std::memory_order_release); }};
}

SpeechView SpeechState::view(std::int64_t local_ns) const {
  std::lock_guard lock(mutex_);
  SpeechView v;
  v.connection = connection_;
  v.clock_ready = clock_.ready();
  v.expression = expression_;
  if (!v.clock_ready) return v;
  v.server_ns = clock_.to_server(local_ns);
  v.error_bound_ns = clock_.error_bound(local_ns);
  v.offset_ns = v.server_ns - local_ns;
  v.round_trip_ns = clock_.min_delay_ns();
  v.reading = anchors_.at(from_ns(v.server_ns));
  if (auto it = timelines_.find(v.reading.utterance); it != timelines_.end()) v.timeline = lend(it->second);
  return v;
}

}  // namespace avspeech
