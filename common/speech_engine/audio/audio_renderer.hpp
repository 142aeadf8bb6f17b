#pragma once
// The heart of every real-time sink: the code the device's callback runs. It moves samples
// from the writer's ring to the device, inserts silence when paused, stopped or starved,
// and reports each discontinuity with its DAC time. It never locks, allocates, logs or
// does I/O: the writer and the clock reach it only through lock-free rings and atomics.
#include <array>
#include <atomic>
#include <cstdint>
#include <span>

#include "common/speech_engine/audio/playback_event.hpp"
#include "common/speech_engine/audio/spsc_ring.hpp"

namespace avspeech {

// What a range of device frames carried; virtual devices keep these as their record of truth.
struct RenderedRun {
  std::int64_t device_frame = 0;
  std::int64_t frames = 0;
  UtteranceId utterance = 0;  // 0 = silence
  SampleIndex position = 0;   // utterance sample of the run's first frame
};

class AudioRenderer {
 public:
  AudioRenderer(int sample_rate, std::size_t ring_samples);

  int sample_rate() const { return sample_rate_; }

  // Writer side (one producer thread at a time).
  // false when the boundary queue is full. With `not_before_dac_ns` (> 0) the utterance's
  // first sample is played by the first device frame whose DAC time is at or after it
  // (silence until then), so that several machines can start together.
  bool begin_utterance(UtteranceId id, std::int64_t not_before_dac_ns = 0);
  std::size_t write(std::span<const std::int16_t> samples);
  bool end_utterance(UtteranceId id);
  std::size_t writable() const { return samples_.writable(); }

  // Any thread.
  void flush() { flush_to_.store(samples_.write_position(), std::memory_order_release); }
  // One thread at a time (the one that stops utterances): utterance `id`'s samples are
  // dropped, the others' kept, whether it is playing (it stops: a stopped event at the
  // sample reached), waiting in the ring behind another (it never starts: no event), or
  // still to be written (dropped as it comes). false when too many discards are pending.
  bool discard(UtteranceId id) { return discards_.push(id); }
  void set_paused(bool paused) { paused_.store(paused, std::memory_order_release); }
  bool paused() const { return paused_.load(std::memory_order_acquire); }
  // Samples written and not yet played.
  std::size_t queued() const { return samples_.readable(); }

  // Callback side. `dac_ns` is when out[0] will be heard; `frame_ns` is the device's
  // nominal frame period. Fills `runs` (if not empty) and returns how many it used.
  std::size_t render(std::span<std::int16_t> out, std::int64_t dac_ns, double frame_ns,
                     std::span<RenderedRun> runs = {});

  // Clock side (one consumer thread).
  SpscRing<PlaybackEvent>& events() { return events_; }
  // Events the callback could not report because the clock did not keep up.
  std::uint64_t dropped_events() const { return dropped_events_.load(std::memory_order_relaxed); }

 private:
  struct Boundary {
    enum class Kind : std::uint8_t { begin, end } kind;
    UtteranceId utterance;
    std::uint64_t ring_position;
    std::int64_t not_before_dac_ns = 0;  // begin: a scheduled start
  };

  void emit(PlaybackEvent::Kind kind, std::int64_t dac_ns);
  // The utterance playing stops here: a stopped event at the sample reached.
  void stop_playing(std::int64_t dac_ns);
  void apply_flush(std::int64_t dac_ns);
  // Takes the discards asked for, stops the playing utterance if it is one, and drops the
  // samples of the one being dropped up to its end.
  void apply_discards(std::int64_t dac_ns);
  bool discarded(UtteranceId id) const;
  void drop();
  void apply_boundaries(std::int64_t dac_ns);
  // Frames of silence still due before a scheduled start at the read position, from the
  // frame heard at `dac_ns` on (0 when none is due).
  std::size_t frames_before_scheduled_start(std::int64_t dac_ns, double frame_ns) const;

  const int sample_rate_;
  SpscRing<std::int16_t> samples_;
  SpscRing<Boundary> boundaries_;
  SpscRing<PlaybackEvent> events_;
  std::atomic<std::uint64_t> flush_to_{0};
  SpscRing<UtteranceId> discards_;
  std::atomic<bool> paused_{false};
  std::atomic<std::uint64_t> dropped_events_{0};

  // Owned by the callback.
  PlaybackState state_ = PlaybackState::stopped;
  UtteranceId utterance_ = 0;
  std::uint64_t utterance_base_ = 0;  // ring position of the utterance's sample 0
  std::int64_t device_frame_ = 0;
  std::uint64_t flushed_to_ = 0;
  // The last discards asked for (ids only grow, so an old one that fell out is long over).
  std::array<UtteranceId, 16> discarded_{};
  std::size_t next_discarded_ = 0;
  UtteranceId dropping_ = 0;  // its samples are skipped until its end boundary
};

}  // namespace avspeech
