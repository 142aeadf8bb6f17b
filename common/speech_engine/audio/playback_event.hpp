#pragma once
// What the audio callback reports to the audio clock, through a lock-free ring.
#include <cstdint>

#include "common/audio_anchor.hpp"
#include "common/time.hpp"

namespace avspeech {

struct PlaybackEvent {
  // What happened at this frame, in the anchors' own words: each event but `periodic`
  // becomes the anchor of that reason. `periodic` is one device buffer (its first frame's
  // DAC time, for the rate estimate); the newest of them becomes the periodic anchor.
  using Kind = AudioAnchor::Reason;
  Kind kind = Kind::periodic;
  PlaybackState state = PlaybackState::stopped;  // state from this frame on
  std::int64_t dac_ns = 0;                       // server time at which `device_frame` is heard
  std::int64_t device_frame = 0;                 // frames the device has played since it opened
  UtteranceId utterance = 0;
  SampleIndex position = 0;                      // sample of `utterance` at that frame
};

}  // namespace avspeech
