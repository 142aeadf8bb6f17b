#include "common/speech_engine/playback/click_track.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/calibration_mark.hpp"

namespace avspeech {
namespace {
// The click's envelope falls to this fraction of its peak by its last sample: sharp onset,
// quick ring-down, no step at the end.
constexpr double kEnvelopeEnd = 0.01;
}  // namespace

ClickTrack::ClickTrack(const ClickTrackOptions& o, std::uint32_t clicks, std::chrono::milliseconds interval,
                       int sample_rate)
    : sample_rate_(sample_rate), clicks_(clicks == 0 ? o.default_clicks : clicks) {
  if (interval.count() == 0) interval = o.default_interval;
  if (clicks_ == 0 || clicks_ > o.max_clicks)
    throw std::invalid_argument("clicks must be 1.." + std::to_string(o.max_clicks));
  if (interval < o.min_interval || interval > o.max_interval)
    throw std::invalid_argument("interval_ms must be " + std::to_string(o.min_interval.count()) + ".." +
                                std::to_string(o.max_interval.count()));
  interval_ = duration_to_samples(interval, sample_rate);
  first_click_ = duration_to_samples(o.lead_in, sample_rate);
  click_samples_ = std::max<SampleIndex>(1, duration_to_samples(o.click_length, sample_rate));
  if (click_samples_ >= interval_) throw std::invalid_argument("the click is longer than the interval");
  length_ = first_click_ + static_cast<SampleIndex>(clicks_) * interval_;
  radians_per_sample_ = 2 * std::numbers::pi * o.click_hz / sample_rate;
  amplitude_ = std::clamp(o.click_volume, 0.0, 1.0) * 32767.0;
  decay_per_sample_ = std::log(kEnvelopeEnd) / static_cast<double>(click_samples_);
}

TimelineChunk ClickTrack::timeline() const {
  TimelineChunk chunk;
  chunk.begin = 0;
  chunk.end = length_;
  chunk.final = true;
  // One pause from the start to the first click, then one per click to the next.
  const auto add_pause = [&](SampleIndex start, SampleIndex end) {
    if (end <= start) return;
    const auto index = static_cast<std::uint32_t>(chunk.phonemes.size());
    chunk.phonemes.push_back({"", start, end - start});
    chunk.visemes.push_back({Viseme::sil, start, end - start, index});
  };
  add_pause(0, first_click_);
  for (std::uint32_t k = 0; k < clicks_; ++k) {
    add_pause(click_at(k), k + 1 < clicks_ ? click_at(k + 1) : length_);
    chunk.marks.push_back({std::string(kCalibrationClickMark), click_at(k)});
  }
  return chunk;
}

std::int16_t ClickTrack::click_sample(SampleIndex offset) const {
  const double t = static_cast<double>(offset);
  // A sine starting at its peak: the very first sample is the loudest, so the click's
  // onset is its first sample, where the mark is.
  return static_cast<std::int16_t>(std::lround(amplitude_ * std::exp(decay_per_sample_ * t) *
                                               std::cos(radians_per_sample_ * t)));
}

void ClickTrack::fill(SampleIndex from, std::span<std::int16_t> out) {
  for (std::size_t i = 0; i < out.size(); ++i) {
    const SampleIndex s = from + static_cast<SampleIndex>(i);
    const SampleIndex since_first = s - first_click_;
    std::int16_t value = 0;
    if (s < length_ && since_first >= 0) {
      const SampleIndex offset = since_first % interval_;
      if (offset < click_samples_) value = click_sample(offset);
    }
    out[i] = value;
  }
}

}  // namespace avspeech
