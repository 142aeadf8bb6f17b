#include "client/core/display_model.hpp"

#include <atomic>
#include <stdexcept>

namespace avspeech {

DisplayModel::DisplayModel(std::size_t kept_utterances, ClockEstimator::Options clock)
    : kept_utterances_(kept_utterances), clock_(clock) {}

void DisplayModel::on_connecting() { connection_ = ConnectionState::connecting; }

void DisplayModel::on_connected() {
  connection_ = ConnectionState::connected;
  anchors_.clear();
  timelines_.clear();
}

void DisplayModel::on_disconnected() {
  connection_ = ConnectionState::disconnected;
  anchors_.clear();
}

void DisplayModel::add_clock_sample(const ClockSample& sample) { clock_.add(sample); }

void DisplayModel::add_anchor(const AudioAnchor& anchor) { anchors_.add(anchor); }

namespace {

// Everything of `chunk` that starts at or after `from`, as a chunk beginning there.
TimelineChunk beyond(const TimelineChunk& chunk, SampleIndex from) {
  TimelineChunk rest;
  rest.begin = from;
  rest.end = chunk.end;
  rest.final = chunk.final;
  const auto keep = [&](const auto& items, auto& out, auto start) {
    for (const auto& item : items)
      if (start(item) >= from) out.push_back(item);
  };
  keep(chunk.phonemes, rest.phonemes, [](const PhonemeSegment& s) { return s.start; });
  keep(chunk.visemes, rest.visemes, [](const VisemeSegment& s) { return s.start; });
  keep(chunk.words, rest.words, [](const WordSegment& s) { return s.start; });
  keep(chunk.sentences, rest.sentences, [](const SentenceStart& s) { return s.start; });
  keep(chunk.marks, rest.marks, [](const Mark& m) { return m.position; });
  return rest;
}

}  // namespace

ChunkOutcome DisplayModel::add_timeline(UtteranceId utterance, int sample_rate, const TimelineChunk& chunk) {
  if (sample_rate <= 0 || chunk.end < chunk.begin) return ChunkOutcome::invalid;
  auto it = timelines_.find(utterance);
  if (it == timelines_.end() || (chunk.begin == 0 && chunk.end > it->second->covered_end())) {
    if (chunk.begin != 0) return ChunkOutcome::gap;  // joined after the start: wait for a whole one
    auto fresh = std::make_shared<UtteranceTimeline>(utterance, sample_rate);
    try {
      fresh->append(chunk);
    } catch (const std::invalid_argument&) {
      return ChunkOutcome::invalid;
    }
    timelines_[utterance] = std::move(fresh);
    while (timelines_.size() > kept_utterances_) timelines_.erase(timelines_.begin());
    return ChunkOutcome::started;
  }
  const SampleIndex known = it->second->covered_end();
  if (chunk.end <= known) return ChunkOutcome::repeated;
  if (chunk.begin > known) return ChunkOutcome::gap;
  // A timeline someone still looks at (a frame's view, taken under its owner's lock) is
  // replaced by an extended copy; one nobody else holds is extended in place. The count is
  // read under the same lock the views are taken under; the fence pairs with the release
  // of the last other owner, so its reads are over before this writes.
  std::shared_ptr<const UtteranceTimeline>& held = it->second;
  std::shared_ptr<UtteranceTimeline> target;
  if (held.use_count() == 1) {
    std::atomic_thread_fence(std::memory_order_acquire);
    target = std::const_pointer_cast<UtteranceTimeline>(held);
  } else {
    target = std::make_shared<UtteranceTimeline>(*held);
  }
  try {
    target->append(chunk.begin == known ? chunk : beyond(chunk, known));
  } catch (const std::invalid_argument&) {
    return ChunkOutcome::invalid;
  }
  held = std::move(target);
  return ChunkOutcome::extended;
}

std::shared_ptr<const UtteranceTimeline> DisplayModel::timeline(UtteranceId utterance) const {
  const auto it = timelines_.find(utterance);
  return it == timelines_.end() ? nullptr : it->second;
}

SpeechView DisplayModel::view(std::int64_t local_ns) const {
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
  v.timeline = timeline(v.reading.utterance);
  return v;
}

}  // namespace avspeech
