#include "client/core/display_model.hpp"

#include <atomic>
#include <stdexcept>

#include "common/saturating_time.hpp"

namespace avspeech {

DisplayModel::DisplayModel(std::size_t kept_utterances, ClockEstimator::Options clock)
    : kept_utterances_(kept_utterances),
      clock_(clock),
      settled_bound_ns_(std::chrono::duration_cast<std::chrono::nanoseconds>(clock.settled_bound).count()),
      settle_samples_(static_cast<int>(clock.burst_samples)) {}

void DisplayModel::on_connecting() { connection_ = ConnectionState::connecting; }

void DisplayModel::on_connected() {
  connection_ = ConnectionState::connected;
  settled_offset_ns_.reset();
  samples_on_connection_ = 0;
  anchors_.clear();
  timelines_.clear();
}

void DisplayModel::on_disconnected() {
  connection_ = ConnectionState::disconnected;
  anchors_.clear();
}

void DisplayModel::add_clock_sample(const ClockSample& sample) {
  clock_.add(sample);
  ++samples_on_connection_;
  if (!settled_offset_ns_ && clock_.ready() &&
      (clock_.error_bound(sample.t4) <= settled_bound_ns_ || samples_on_connection_ >= settle_samples_))
    settled_offset_ns_ = clock_.offset_ns(sample.t4);
}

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

std::variant<ChunkOutcome, DisplayModel::Extension> DisplayModel::begin_timeline(UtteranceId utterance, int sample_rate,
                                                                                const TimelineChunk& chunk) {
  if (sample_rate <= 0 || chunk.end < chunk.begin) return ChunkOutcome::invalid;
  auto it = timelines_.find(utterance);
  if (it == timelines_.end()) {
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
  const UtteranceTimeline& timeline = *it->second;
  const SampleIndex known = timeline.covered_end();
  if (chunk.begin > known) return ChunkOutcome::gap;
  const bool closes = chunk.end == known && chunk.final && !timeline.finished();
  if (chunk.end < known || (chunk.end == known && !closes)) return ChunkOutcome::repeated;
  TimelineChunk part = chunk.begin == known ? chunk : beyond(chunk, known);
  // Views are taken under the caller's lock, as this runs: a count of one means no view holds
  // the timeline, and the fence pairs with the release of the last view that did, so its
  // reads are over before the append writes.
  if (it->second.use_count() == 1) {
    std::atomic_thread_fence(std::memory_order_acquire);
    try {
      std::const_pointer_cast<UtteranceTimeline>(it->second)->append(part);
    } catch (const std::invalid_argument&) {
      return ChunkOutcome::invalid;
    }
    return ChunkOutcome::extended;
  }
  return Extension{utterance, it->second, std::move(part), nullptr};
}

ChunkOutcome DisplayModel::build(Extension& e) {
  try {
    auto extended = std::make_shared<UtteranceTimeline>(*e.base);
    extended->append(e.part);
    e.extended = std::move(extended);
    return ChunkOutcome::extended;
  } catch (const std::invalid_argument&) {
    return ChunkOutcome::invalid;
  }
}

void DisplayModel::finish_timeline(Extension e) {
  // Installed only over the timeline it was built from (a welcome may have forgotten it).
  auto it = timelines_.find(e.utterance);
  if (e.extended && it != timelines_.end() && it->second == e.base) it->second = std::move(e.extended);
}

ChunkOutcome DisplayModel::add_timeline(UtteranceId utterance, int sample_rate, const TimelineChunk& chunk) {
  auto begun = begin_timeline(utterance, sample_rate, chunk);
  if (auto* outcome = std::get_if<ChunkOutcome>(&begun)) return *outcome;
  Extension& extension = std::get<Extension>(begun);
  const ChunkOutcome outcome = build(extension);
  finish_timeline(std::move(extension));
  return outcome;
}

std::shared_ptr<const UtteranceTimeline> DisplayModel::timeline(UtteranceId utterance) const {
  const auto it = timelines_.find(utterance);
  return it == timelines_.end() ? nullptr : it->second;
}

SpeechView DisplayModel::heard_at(ServerTime t) const {
  SpeechView v;
  v.connection = connection_;
  v.expression = expression_;
  v.life_seed = life_seed_;
  v.look = look_;
  v.server_ns = to_ns(t);
  v.reading = anchors_.at(t);
  v.timeline = timeline(v.reading.utterance);
  return v;
}

SpeechView DisplayModel::view(LocalTime local) const {
  if (!clock_.ready()) {
    SpeechView v;
    v.connection = connection_;
    v.expression = expression_;
    v.life_seed = life_seed_;
    v.look = look_;
    return v;
  }
  const std::int64_t local_ns = to_ns(local);
  SpeechView v = heard_at(from_ns(clock_.to_server(local_ns)));
  v.clock_ready = true;
  v.error_bound_ns = clock_.error_bound(local_ns);
  v.offset_ns = saturating_sub(v.server_ns, local_ns);
  v.clock_settled = settled_offset_ns_.has_value();
  if (settled_offset_ns_) v.offset_moved_ns = saturating_sub(v.offset_ns, *settled_offset_ns_);
  v.round_trip_ns = clock_.min_delay_ns();
  return v;
}

}  // namespace avspeech
