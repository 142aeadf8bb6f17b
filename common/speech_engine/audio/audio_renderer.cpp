#include "common/speech_engine/audio/audio_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace avspeech {

AudioRenderer::AudioRenderer(int sample_rate, std::size_t ring_samples)
    : sample_rate_(sample_rate), samples_(ring_samples), boundaries_(256), events_(8192), discards_(16) {}

bool AudioRenderer::begin_utterance(UtteranceId id, std::int64_t not_before_dac_ns) {
  return boundaries_.push({Boundary::Kind::begin, id, samples_.write_position(), not_before_dac_ns});
}

std::size_t AudioRenderer::write(std::span<const std::int16_t> samples) { return samples_.write(samples); }

bool AudioRenderer::end_utterance(UtteranceId id) {
  return boundaries_.push({Boundary::Kind::end, id, samples_.write_position()});
}

void AudioRenderer::emit(PlaybackEvent::Kind kind, std::int64_t dac_ns) {
  // device_frame_ is advanced per run below, so it always names the frame at dac_ns.
  const SampleIndex position =
      utterance_ != 0 ? static_cast<SampleIndex>(samples_.read_position() - utterance_base_) : 0;
  if (!events_.push({kind, state_, dac_ns, device_frame_, utterance_, position}))
    dropped_events_.fetch_add(1, std::memory_order_relaxed);
}

void AudioRenderer::stop_playing(std::int64_t dac_ns) {
  // Reported before the skip: the position is the sample reached, not the one discarded to.
  state_ = paused_.load(std::memory_order_acquire) ? PlaybackState::paused : PlaybackState::stopped;
  emit(PlaybackEvent::Kind::stopped, dac_ns);
  utterance_ = 0;
}

void AudioRenderer::apply_flush(std::int64_t dac_ns) {
  const std::uint64_t target = flush_to_.load(std::memory_order_acquire);
  if (target <= flushed_to_) return;
  flushed_to_ = target;
  if (utterance_ != 0) stop_playing(dac_ns);
  samples_.skip_to(target);
  while (const Boundary* b = boundaries_.peek()) {
    if (b->ring_position >= target) break;
    boundaries_.pop();
  }
  dropping_ = 0;
}

bool AudioRenderer::discarded(UtteranceId id) const {
  return id != 0 && std::find(discarded_.begin(), discarded_.end(), id) != discarded_.end();
}

void AudioRenderer::apply_discards(std::int64_t dac_ns) {
  while (const std::optional<UtteranceId> id = discards_.pop()) {
    discarded_[next_discarded_] = *id;
    next_discarded_ = (next_discarded_ + 1) % discarded_.size();
  }
  if (utterance_ != 0 && discarded(utterance_)) {
    dropping_ = utterance_;
    stop_playing(dac_ns);
  }
  drop();
}

void AudioRenderer::drop() {
  if (dropping_ == 0) return;
  // The write position first: samples written after its end boundary are another's, and
  // once they are visible so is that boundary.
  const std::uint64_t written = samples_.write_position();
  const Boundary* b = boundaries_.peek();
  if (!b) {  // its end is still to come: all there is so far is its
    samples_.skip_to(written);
    return;
  }
  samples_.skip_to(b->ring_position);
  if (b->kind == Boundary::Kind::end && b->utterance == dropping_) boundaries_.pop();
  dropping_ = 0;
}

void AudioRenderer::apply_boundaries(std::int64_t dac_ns) {
  while (const Boundary* b = boundaries_.peek()) {
    if (b->ring_position != samples_.read_position()) return;
    if (b->kind == Boundary::Kind::begin) {
      if (discarded(b->utterance)) {  // stopped while it waited: it never starts
        dropping_ = b->utterance;
        boundaries_.pop();
        drop();
        continue;
      }
      if (samples_.readable() == 0) return;  // "started" means its first sample is heard
      if (b->not_before_dac_ns > dac_ns) return;  // scheduled for later
      utterance_ = b->utterance;
      utterance_base_ = b->ring_position;
      state_ = PlaybackState::playing;
      emit(PlaybackEvent::Kind::started, dac_ns);
    } else if (b->utterance == utterance_) {
      state_ = PlaybackState::stopped;
      emit(PlaybackEvent::Kind::ended, dac_ns);
      utterance_ = 0;
    }
    boundaries_.pop();
  }
}

std::size_t AudioRenderer::frames_before_scheduled_start(std::int64_t dac_ns, double frame_ns) const {
  const Boundary* b = boundaries_.peek();
  if (!b || b->kind != Boundary::Kind::begin || b->ring_position != samples_.read_position() ||
      b->not_before_dac_ns <= dac_ns)
    return 0;
  return static_cast<std::size_t>(std::ceil(static_cast<double>(b->not_before_dac_ns - dac_ns) / frame_ns));
}

std::size_t AudioRenderer::render(std::span<std::int16_t> out, std::int64_t dac_ns, double frame_ns,
                                  std::span<RenderedRun> runs) {
  std::size_t used_runs = 0;
  const auto record = [&](std::size_t frames, UtteranceId utterance, SampleIndex position) {
    if (frames == 0 || runs.empty()) return;
    RenderedRun& last = runs[used_runs > 0 ? used_runs - 1 : 0];
    const bool extends = used_runs > 0 && last.utterance == utterance &&
                         (utterance == 0 || last.position + last.frames == position);
    if (extends) last.frames += static_cast<std::int64_t>(frames);
    else if (used_runs < runs.size())
      runs[used_runs++] = {device_frame_, static_cast<std::int64_t>(frames), utterance, position};
  };
  const auto time_of = [&](std::size_t k) { return dac_ns + std::llround(static_cast<double>(k) * frame_ns); };
  const auto silence = [&](std::size_t from) {
    std::fill(out.begin() + static_cast<std::ptrdiff_t>(from), out.end(), std::int16_t{0});
    record(out.size() - from, 0, 0);
    device_frame_ += static_cast<std::int64_t>(out.size() - from);
  };

  apply_flush(dac_ns);
  apply_discards(dac_ns);
  emit(PlaybackEvent::Kind::periodic, dac_ns);

  if (paused_.load(std::memory_order_acquire)) {
    if (state_ != PlaybackState::paused) {
      state_ = PlaybackState::paused;
      emit(PlaybackEvent::Kind::paused, dac_ns);
    }
    silence(0);
    return used_runs;
  }
  if (state_ == PlaybackState::paused) {
    state_ = utterance_ != 0 ? PlaybackState::playing : PlaybackState::stopped;
    emit(PlaybackEvent::Kind::resumed, dac_ns);
  }

  std::size_t k = 0;
  while (k < out.size()) {
    apply_boundaries(time_of(k));
    if (dropping_ != 0) {  // the rest of a discarded utterance is still to be written
      silence(k);
      return used_runs;
    }
    if (const std::size_t wait = frames_before_scheduled_start(time_of(k), frame_ns); wait > 0) {
      const std::size_t n = std::min(wait, out.size() - k);
      std::fill_n(out.begin() + static_cast<std::ptrdiff_t>(k), n, std::int16_t{0});
      record(n, 0, 0);
      device_frame_ += static_cast<std::int64_t>(n);
      k += n;
      continue;
    }
    const Boundary* next = boundaries_.peek();
    const std::uint64_t until_boundary =
        next ? next->ring_position - samples_.read_position() : std::numeric_limits<std::uint64_t>::max();
    const std::size_t n = static_cast<std::size_t>(
        std::min<std::uint64_t>({out.size() - k, samples_.readable(), until_boundary}));
    if (n == 0) {
      if (state_ == PlaybackState::playing) {
        state_ = PlaybackState::stalled;
        emit(PlaybackEvent::Kind::underrun, time_of(k));
      }
      silence(k);
      return used_runs;
    }
    if (state_ == PlaybackState::stalled) {
      state_ = PlaybackState::playing;
      emit(PlaybackEvent::Kind::recovered, time_of(k));
    }
    const SampleIndex position =
        utterance_ != 0 ? static_cast<SampleIndex>(samples_.read_position() - utterance_base_) : 0;
    samples_.read(out.subspan(k, n));
    record(n, utterance_, position);
    device_frame_ += static_cast<std::int64_t>(n);
    k += n;
  }
  return used_runs;
}

}  // namespace avspeech
