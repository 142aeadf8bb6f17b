#include "common/speech_engine/listen/loudness_finder.hpp"

#include <algorithm>
#include <cmath>

namespace avspeech {
namespace {

// The loudest level a voice may be taken to have before any is heard: the first soft frames of
// an utterance are not "loud" because nothing louder came yet.
constexpr double kLeastPeakDb = -20;

// eSpeak NG's English names for a resting face, a mid vowel and an open one: the viseme mapping
// turns them into sil, E and aa like any other phoneme.
const char* name_of(int c) { return c == 0 ? "" : c == 1 ? "ə" : "a"; }

}  // namespace

LoudnessFinder::LoudnessFinder(LoudnessSettings settings, int sample_rate)
    : settings_(settings), frame_(std::max<SampleIndex>(1, ms_to_samples(settings.frame_ms, sample_rate))),
      min_run_frames_(static_cast<std::size_t>(std::max(1.0, std::ceil(settings.min_run_ms / settings.frame_ms)))),
      peak_db_(kLeastPeakDb) {}

EngineEvent LoudnessFinder::event_for(Class c, SampleIndex at) {
  EngineEvent e;
  e.type = EngineEvent::Type::phoneme;
  e.sample = at;
  e.name = name_of(c);
  return e;
}

LoudnessFinder::Class LoudnessFinder::classify(double level_db) {
  peak_db_ = std::max(peak_db_, level_db);
  if (level_db < settings_.silence_db || level_db < peak_db_ - settings_.rest_below_peak_db) return rest;
  return level_db >= peak_db_ - settings_.open_below_peak_db ? open : mid;
}

void LoudnessFinder::add(std::span<const std::int16_t> audio) {
  for (const std::int16_t s : audio) {
    const double x = s / 32768.0;
    partial_sum_ += x * x;
    if (++partial_count_ < frame_) continue;
    raw_.push_back(classify(10 * std::log10(partial_sum_ / static_cast<double>(frame_) + 1e-12)));
    partial_sum_ = 0;
    partial_count_ = 0;
  }
  decide(false);
}

void LoudnessFinder::decide(bool to_the_end) {
  const auto at = [&](std::size_t frame) { return static_cast<SampleIndex>(frame) * frame_; };
  if (!started_ && !raw_.empty()) {
    started_ = true;
    current_ = raw_.front();
    if (at(0) >= skip_) decided_.push_back(event_for(current_, 0));
  }
  // A new class counts from its first frame once it has lasted min_run frames (or reached the end).
  while (next_frame_ < raw_.size()) {
    const Class c = raw_[next_frame_];
    if (c != current_) {
      std::size_t run = 1;
      while (next_frame_ + run < raw_.size() && run < min_run_frames_ && raw_[next_frame_ + run] == c) ++run;
      const bool ended = next_frame_ + run >= raw_.size();
      if (run < min_run_frames_ && ended && !to_the_end) return;  // not known yet
      if (run >= min_run_frames_ || ended) {
        current_ = c;
        if (at(next_frame_) >= skip_) decided_.push_back(event_for(c, at(next_frame_)));
      }
    }
    ++next_frame_;
  }
}

void LoudnessFinder::take(std::vector<EngineEvent>& out) {
  out.insert(out.end(), decided_.begin(), decided_.end());
  decided_.clear();
}

SampleIndex LoudnessFinder::settled() const {
  if (end_ >= 0) return end_;
  return std::max(skip_, static_cast<SampleIndex>(next_frame_) * frame_);
}

void LoudnessFinder::skip_to(SampleIndex until) {
  if (until <= skip_) return;
  skip_ = until;
  std::erase_if(decided_, [&](const EngineEvent& e) { return e.sample < until; });
  // The sound at `until` is the class in force there.
  decided_.insert(decided_.begin(), event_for(current_, until));
}

void LoudnessFinder::finish(SampleIndex end) {
  decide(true);
  end_ = std::max(end, skip_);
}

std::vector<EngineEvent> LoudnessFinder::events_between(SampleIndex from, SampleIndex to) const {
  std::vector<EngineEvent> out;
  if (to <= from) return out;
  const auto frame_of = [&](SampleIndex s) {
    return std::min(static_cast<std::size_t>(std::max<SampleIndex>(0, s) / frame_), raw_.empty() ? 0 : raw_.size() - 1);
  };
  Class c = raw_.empty() ? rest : raw_[frame_of(from)];
  out.push_back(event_for(c, from));
  for (std::size_t f = frame_of(from) + 1; f < raw_.size(); ++f) {
    const SampleIndex at = static_cast<SampleIndex>(f) * frame_;
    if (at >= to) break;
    if (raw_[f] == c) continue;
    c = raw_[f];
    out.push_back(event_for(c, at));
  }
  return out;
}

}  // namespace avspeech
