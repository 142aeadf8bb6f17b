#pragma once
// An audio clock anchor: from `server_time` on, utterance `utterance` is heard at sample
// `position`, advancing at `rate_millihertz` / 1000 samples per second while playing.
#include <cstdint>

#include "common/time.hpp"
#include "server/audio/playback_event.hpp"

namespace avspeech {

struct AudioAnchor {
  enum class Reason : std::uint8_t { started, ended, stopped, paused, resumed, underrun, recovered, periodic };
  ServerTime server_time{};
  UtteranceId utterance = 0;
  SampleIndex position = 0;
  std::int64_t rate_millihertz = 0;  // integer on the wire; 22050 Hz = 22'050'000
  PlaybackState state = PlaybackState::stopped;
  Reason reason = Reason::periodic;

  // Fractional sample heard at t (t at or after server_time).
  double position_at(ServerTime t) const {
    if (state != PlaybackState::playing) return static_cast<double>(position);
    const double seconds = static_cast<double>((t - server_time).count()) * 1e-9;
    return static_cast<double>(position) + seconds * static_cast<double>(rate_millihertz) * 1e-3;
  }
};

const char* reason_name(AudioAnchor::Reason reason);
const char* state_name(PlaybackState state);

}  // namespace avspeech
