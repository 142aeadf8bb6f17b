#include "common/timeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/timeline_lookup.hpp"

namespace avspeech {
namespace {

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("timeline chunk rejected: ") + what);
}

// Segments of one kind must be sorted, non-overlapping, inside [begin, end] and must not
// overlap the last segment already stored.
template <typename Segment>
void check_segments(const std::vector<Segment>& existing, const std::vector<Segment>& added,
                    const TimelineChunk& chunk, const char* kind) {
  SampleIndex previous_end = existing.empty() ? 0 : existing.back().end();
  for (const auto& s : added) {
    require(s.duration >= 0, kind);
    // Inside [begin, end], checked without computing start + duration first: a chunk from a
    // server may hold any int64 (begin is never negative: the first chunk begins at 0).
    require(s.start >= chunk.begin && s.start <= chunk.end && s.duration <= chunk.end - s.start, kind);
    require(s.start >= previous_end, kind);
    previous_end = s.end();
  }
}

// Point items (sentence starts, marks) lie in [begin, end), or exactly at the end of the
// final chunk, in order.
template <typename Point>
void check_points(const std::vector<Point>& existing, const std::vector<Point>& added, const TimelineChunk& chunk,
                  SampleIndex Point::*position, const char* kind) {
  SampleIndex previous = existing.empty() ? 0 : existing.back().*position;
  for (const auto& item : added) {
    const SampleIndex p = item.*position;
    require(p >= chunk.begin && (p < chunk.end || (chunk.final && p == chunk.end)), kind);
    require(p >= previous, kind);
    previous = p;
  }
}

// Prosody frames lie in [begin, end), one per position, in order, with finite values (a
// frame's measures are never NaN: a display interpolates between them).
void check_prosody(const std::vector<ProsodyFrame>& existing, const TimelineChunk& chunk) {
  const ProsodyFrame* previous = existing.empty() ? nullptr : &existing.back();
  for (const auto& f : chunk.prosody) {
    require(f.position >= chunk.begin && f.position < chunk.end, "prosody");
    require(!previous || f.position > previous->position, "prosody");
    require(std::isfinite(f.f0_hz) && f.f0_hz >= 0 && std::isfinite(f.loudness_db), "prosody");
    previous = &f;
  }
}

// The last segment starting at or before p, if p lies inside it.
template <typename Segment>
const Segment* segment_at(const std::vector<Segment>& segments, SampleIndex p) {
  const Segment* s = last_starting_by(segments, &Segment::start, p);
  return s && p < s->end() ? s : nullptr;
}

template <typename T>
void append_all(std::vector<T>& to, const std::vector<T>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

}  // namespace

UtteranceTimeline::UtteranceTimeline(UtteranceId id, int sample_rate) : id_(id), sample_rate_(sample_rate) {
  if (sample_rate <= 0) throw std::invalid_argument("sample rate must be positive");
}

void UtteranceTimeline::append(const TimelineChunk& chunk) {
  require(!finished_, "utterance already finished");
  require(chunk.begin == covered_end_, "does not start where the timeline ends");
  require(chunk.end >= chunk.begin, "ends before it begins");
  check_segments(phonemes_, chunk.phonemes, chunk, "phonemes");
  for (const auto& p : chunk.phonemes) require(p.closure >= 0 && p.closure <= p.duration, "phoneme closure");
  check_segments(visemes_, chunk.visemes, chunk, "visemes");
  check_segments(words_, chunk.words, chunk, "words");
  for (const auto& v : chunk.visemes)
    require(v.phoneme < phonemes_.size() + chunk.phonemes.size(), "viseme refers to an unknown phoneme");
  check_points(sentences_, chunk.sentences, chunk, &SentenceStart::start, "sentences");
  check_points(marks_, chunk.marks, chunk, &Mark::position, "marks");
  check_prosody(prosody_, chunk);

  append_all(phonemes_, chunk.phonemes);
  append_all(visemes_, chunk.visemes);
  append_all(words_, chunk.words);
  append_all(sentences_, chunk.sentences);
  append_all(marks_, chunk.marks);
  append_all(prosody_, chunk.prosody);
  covered_end_ = chunk.end;
  finished_ = chunk.final;
}

const PhonemeSegment* UtteranceTimeline::phoneme_at(SampleIndex p) const { return segment_at(phonemes_, p); }

std::optional<std::uint32_t> UtteranceTimeline::phoneme_index_at(SampleIndex p) const {
  const PhonemeSegment* s = phoneme_at(p);
  if (!s) return std::nullopt;
  return static_cast<std::uint32_t>(s - phonemes_.data());
}

const VisemeSegment* UtteranceTimeline::viseme_segment_at(SampleIndex p) const { return segment_at(visemes_, p); }

Viseme UtteranceTimeline::viseme_at(SampleIndex p) const {
  const VisemeSegment* s = viseme_segment_at(p);
  return s ? s->viseme : Viseme::sil;
}

const WordSegment* UtteranceTimeline::word_at(SampleIndex p) const { return segment_at(words_, p); }

const SentenceStart* UtteranceTimeline::sentence_at(SampleIndex p) const {
  if (p < 0 || (finished_ && p >= covered_end_)) return nullptr;
  return last_starting_by(sentences_, &SentenceStart::start, p);
}

TimelineChunk UtteranceTimeline::as_chunk() const {
  TimelineChunk c;
  c.begin = 0;
  c.end = covered_end_;
  c.final = finished_;
  c.phonemes = phonemes_;
  c.visemes = visemes_;
  c.words = words_;
  c.sentences = sentences_;
  c.marks = marks_;
  c.prosody = prosody_;
  return c;
}

void append_prosody_run(std::vector<ProsodyFrame>& frames, SampleIndex first, std::int64_t hop,
                        std::span<const float> f0_hz, std::span<const float> loudness_db) {
  require(f0_hz.size() == loudness_db.size(), "a prosody run's lists differ in length");
  if (f0_hz.empty()) return;
  require(f0_hz.size() == 1 || hop > 0, "a prosody run's hop is not positive");
  const auto last_step = static_cast<std::int64_t>(f0_hz.size() - 1);
  require(hop == 0 || last_step <= (std::numeric_limits<SampleIndex>::max() - std::max<SampleIndex>(first, 0)) / hop,
          "a prosody run passes the end of time");
  for (std::size_t k = 0; k < f0_hz.size(); ++k)
    frames.push_back({first + static_cast<std::int64_t>(k) * hop, f0_hz[k], loudness_db[k]});
}

void extend(TimelineChunk& chunk, const TimelineChunk& next) {
  const auto append = [](auto& into, const auto& from) { into.insert(into.end(), from.begin(), from.end()); };
  chunk.end = next.end;
  chunk.final = next.final;
  append(chunk.phonemes, next.phonemes);
  append(chunk.visemes, next.visemes);
  append(chunk.words, next.words);
  append(chunk.sentences, next.sentences);
  append(chunk.marks, next.marks);
  append(chunk.prosody, next.prosody);
}

}  // namespace avspeech
