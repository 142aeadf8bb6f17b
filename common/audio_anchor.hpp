#pragma once
// An audio clock anchor: from `server_time` on, utterance `utterance` is heard at sample
// `position`, advancing at `rate_millihertz` / 1000 samples per second while playing.
// The server's audio clock issues them; displays receive them and keep a short history.
#include <cstdint>
#include <deque>

#include "common/saturating_time.hpp"
#include "common/time.hpp"

namespace avspeech {

enum class PlaybackState : std::uint8_t { stopped, playing, paused, stalled };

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
    // Both times may come from the server, any int64: the difference saturates.
    const double seconds = static_cast<double>(saturating_sub(t, server_time).count()) * 1e-9;
    return static_cast<double>(position) + seconds * static_cast<double>(rate_millihertz) * 1e-3;
  }
};

const char* reason_name(AudioAnchor::Reason reason);
const char* state_name(PlaybackState state);

// What is heard at a moment, according to an anchor history.
struct AudioReading {
  UtteranceId utterance = 0;
  double position = 0;  // fractional sample
  PlaybackState state = PlaybackState::stopped;
  ServerTime since{};  // the anchor's time: how long this state has held
};

// The newest anchors, in time order. Anchors are issued for DAC times that may still lie
// in the future (the output latency), so a reading uses the newest anchor at or before t.
class AnchorHistory {
 public:
  explicit AnchorHistory(std::size_t capacity = 64) : capacity_(capacity) {}
  void add(const AudioAnchor& anchor);  // kept sorted by server_time
  AudioReading at(ServerTime t) const;
  const AudioAnchor* latest() const { return anchors_.empty() ? nullptr : &anchors_.back(); }
  const std::deque<AudioAnchor>& all() const { return anchors_; }
  void clear() { anchors_.clear(); }

 private:
  std::size_t capacity_;
  std::deque<AudioAnchor> anchors_;
};

}  // namespace avspeech
