#include "server/live/voice_segmenter.hpp"

#include <algorithm>
#include <cmath>
#include <utility>  // std::exchange

namespace avspeech::live {
namespace {

std::uint64_t frames_in(std::chrono::milliseconds duration, int sample_rate) {
  return static_cast<std::uint64_t>(duration.count()) * static_cast<std::uint64_t>(sample_rate) / 1000;
}

}  // namespace

double level_dbfs(std::span<const std::int16_t> samples) {
  if (samples.empty()) return -120;
  double sum = 0;
  for (const std::int16_t s : samples) sum += static_cast<double>(s) * s;
  const double mean_square = sum / static_cast<double>(samples.size()) / (32768.0 * 32768.0);
  return mean_square > 1e-12 ? 10 * std::log10(mean_square) : -120;
}

VoiceSegmenter::VoiceSegmenter(const LiveInputSettings& settings, int sample_rate, int channels)
    : settings_(settings), channels_(static_cast<std::size_t>(std::max(channels, 1))),
      frame_frames_(std::max<std::uint64_t>(1, frames_in(settings.frame, sample_rate))),
      onset_frames_(frames_in(settings.onset, sample_rate)), pre_roll_frames_(frames_in(settings.pre_roll, sample_rate)),
      hangover_frames_(frames_in(settings.hangover, sample_rate)),
      max_frames_(std::max<std::uint64_t>(1, frames_in(settings.max_utterance, sample_rate))),
      piece_frames_(std::max<std::uint64_t>(1, frames_in(settings.piece, sample_rate))) {}

void VoiceSegmenter::add(std::span<const std::int16_t> samples, std::vector<SegmentStep>& out) {
  const std::size_t frame_samples = static_cast<std::size_t>(frame_frames_) * channels_;
  while (!samples.empty()) {
    const std::size_t take = std::min(samples.size(), frame_samples - partial_.size());
    partial_.insert(partial_.end(), samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(take));
    samples = samples.subspan(take);
    if (partial_.size() < frame_samples) break;
    on_frame(partial_, out);
    next_frame_ += frame_frames_;
    partial_.clear();
  }
}

void VoiceSegmenter::lost(std::uint64_t frames) {
  if (frames == 0) return;
  // The partial frame and what the pre-roll would take are no longer next to what follows.
  partial_.clear();
  history_.clear();
  voiced_frames_ = 0;
  next_frame_ += frames;
}

void VoiceSegmenter::finish(std::vector<SegmentStep>& out) {
  if (!in_utterance_) return;
  unsent_.insert(unsent_.end(), partial_.begin(), partial_.end());
  partial_.clear();
  close(out);
}

void VoiceSegmenter::on_frame(std::span<const std::int16_t> frame, std::vector<SegmentStep>& out) {
  last_level_db_ = level_dbfs(frame);
  if (!in_utterance_) {
    history_.insert(history_.end(), frame.begin(), frame.end());
    const std::size_t keep = static_cast<std::size_t>(pre_roll_frames_) * channels_;
    if (history_.size() > keep) history_.erase(history_.begin(), history_.end() - static_cast<std::ptrdiff_t>(keep));
    voiced_frames_ = last_level_db_ >= settings_.onset_db ? voiced_frames_ + frame_frames_ : 0;
    if (voiced_frames_ < std::max(onset_frames_, std::uint64_t{1})) return;
    const std::uint64_t end = next_frame_ + frame_frames_;
    const std::uint64_t first = end - history_.size() / channels_;
    open(out, first, std::move(history_));
    history_.clear();
    return;
  }
  unsent_.insert(unsent_.end(), frame.begin(), frame.end());
  utterance_frames_ += frame_frames_;
  silent_frames_ = last_level_db_ < settings_.release_db ? silent_frames_ + frame_frames_ : 0;
  if (silent_frames_ >= hangover_frames_) {
    close(out);
    return;
  }
  if (utterance_frames_ >= max_frames_) {
    // Talk that goes on: the next utterance continues the audio without a gap or a pre-roll.
    close(out);
    open(out, next_frame_ + frame_frames_, {});
    return;
  }
  if (unsent_.size() >= static_cast<std::size_t>(piece_frames_) * channels_) {
    const std::uint64_t first = unsent_first_;
    unsent_first_ += unsent_.size() / channels_;
    out.push_back({SegmentStep::Kind::append, std::exchange(unsent_, {}), first});
  }
}

void VoiceSegmenter::open(std::vector<SegmentStep>& out, std::uint64_t first_frame, std::vector<std::int16_t> pre_roll) {
  in_utterance_ = true;
  utterance_frames_ = pre_roll.size() / channels_;
  unsent_first_ = first_frame + utterance_frames_;
  unsent_.clear();
  silent_frames_ = 0;
  out.push_back({SegmentStep::Kind::open, std::move(pre_roll), first_frame});
}

void VoiceSegmenter::close(std::vector<SegmentStep>& out) {
  in_utterance_ = false;
  voiced_frames_ = 0;
  history_.clear();
  const std::uint64_t first = unsent_first_;
  out.push_back({SegmentStep::Kind::close, std::exchange(unsent_, {}), first});
}

}  // namespace avspeech::live
