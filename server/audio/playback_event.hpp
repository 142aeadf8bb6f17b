#pragma once
// What the audio callback reports to the audio clock, through a lock-free ring.
#include <cstdint>

#include "common/audio_anchor.hpp"
#include "common/time.hpp"

namespace avspeech {

struct PlaybackEvent {
  enum class Kind : std::uint8_t {
    tick,       // one device buffer: its first frame's DAC time, for the rate estimate
    started,    // first sample of an utterance at the DAC
    ended,      // the utterance's last sample has been played
    stopped,    // the rest of the utterance was discarded (stop, interrupt)
    paused,
    resumed,
    underrun,   // no samples while an utterance was playing: position stands still
    recovered,  // samples again after an underrun
  };
  Kind kind = Kind::tick;
  PlaybackState state = PlaybackState::stopped;  // state from this frame on
  std::int64_t dac_ns = 0;                       // server time at which `device_frame` is heard
  std::int64_t device_frame = 0;                 // frames the device has played since it opened
  UtteranceId utterance = 0;
  SampleIndex position = 0;                      // sample of `utterance` at that frame
};

}  // namespace avspeech
