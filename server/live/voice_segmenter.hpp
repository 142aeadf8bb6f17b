#pragma once
// Cuts a live recording into utterances by its level: a simple voice-activity detector with
// hysteresis. Voice (frames at least onset_db loud) lasting `onset` opens an utterance that
// starts `pre_roll` earlier; silence (frames below release_db) lasting `hangover` closes it, and
// so does reaching max_utterance, when the next one opens at once. In between the audio goes out
// in pieces of `piece`. Pure logic: the caller carries the steps to the speech service.
#include <cstdint>
#include <span>
#include <vector>

#include "common/speech_engine/listen/audio_input_settings.hpp"

namespace avspeech::live {

struct SegmentStep {
  enum class Kind { open, append, close };
  Kind kind = Kind::append;
  std::vector<std::int16_t> samples;  // interleaved frames (open: the pre-roll; close: the rest)
  std::uint64_t first_frame = 0;      // frame of the recording that samples[0] is
};

class VoiceSegmenter {
 public:
  VoiceSegmenter(const LiveInputSettings& settings, int sample_rate, int channels);

  // Takes the next samples of the recording (interleaved, any number of whole frames) and
  // appends what they cause to `out`.
  void add(std::span<const std::int16_t> samples, std::vector<SegmentStep>& out);
  // `frames` of the recording were lost before the next add(): the pre-roll does not reach
  // across the gap, and an open utterance goes on (the gap is not silence, just missing).
  void lost(std::uint64_t frames);
  // Closes an open utterance with what it has (at shutdown).
  void finish(std::vector<SegmentStep>& out);

  bool in_utterance() const { return in_utterance_; }
  std::uint64_t frames_seen() const { return next_frame_; }
  // The level of the last whole frame, dBFS (for the log and the tests).
  double last_level_db() const { return last_level_db_; }

 private:
  void on_frame(std::span<const std::int16_t> frame, std::vector<SegmentStep>& out);
  void open(std::vector<SegmentStep>& out, std::uint64_t first_frame, std::vector<std::int16_t> pre_roll);
  void close(std::vector<SegmentStep>& out);

  const LiveInputSettings settings_;
  const std::size_t channels_;
  const std::uint64_t frame_frames_;   // frames per level frame
  const std::uint64_t onset_frames_, pre_roll_frames_, hangover_frames_, max_frames_, piece_frames_;

  std::vector<std::int16_t> partial_;  // the start of a level frame still arriving
  std::uint64_t next_frame_ = 0;       // recording frame of partial_[0]
  double last_level_db_ = -120;

  // Between utterances: the recent audio a pre-roll is taken from (since the last close).
  std::vector<std::int16_t> history_;
  std::uint64_t voiced_frames_ = 0;  // consecutive voice

  // In an utterance.
  bool in_utterance_ = false;
  std::vector<std::int16_t> unsent_;
  std::uint64_t unsent_first_ = 0;
  std::uint64_t utterance_frames_ = 0;
  std::uint64_t silent_frames_ = 0;  // consecutive silence
};

// The RMS level of interleaved int16 samples, dBFS (-120 for digital silence).
double level_dbfs(std::span<const std::int16_t> samples);

}  // namespace avspeech::live
