#include "common/anchor_proto.hpp"

namespace avspeech {

v1::PlaybackState to_proto(PlaybackState state) {
  switch (state) {
    case PlaybackState::stopped: return v1::PLAYBACK_STOPPED;
    case PlaybackState::playing: return v1::PLAYBACK_PLAYING;
    case PlaybackState::paused: return v1::PLAYBACK_PAUSED;
    case PlaybackState::stalled: return v1::PLAYBACK_STALLED;
  }
  return v1::PLAYBACK_STOPPED;
}

PlaybackState from_proto(v1::PlaybackState state) {
  switch (state) {
    case v1::PLAYBACK_STOPPED: return PlaybackState::stopped;
    case v1::PLAYBACK_PLAYING: return PlaybackState::playing;
    case v1::PLAYBACK_PAUSED: return PlaybackState::paused;
    case v1::PLAYBACK_STALLED: return PlaybackState::stalled;
    default: return PlaybackState::stopped;  // a newer peer's state, or protobuf's sentinels
  }
}

v1::AnchorReason to_proto(AudioAnchor::Reason reason) {
  using Reason = AudioAnchor::Reason;
  switch (reason) {
    case Reason::started: return v1::ANCHOR_STARTED;
    case Reason::ended: return v1::ANCHOR_ENDED;
    case Reason::stopped: return v1::ANCHOR_STOPPED;
    case Reason::paused: return v1::ANCHOR_PAUSED;
    case Reason::resumed: return v1::ANCHOR_RESUMED;
    case Reason::underrun: return v1::ANCHOR_UNDERRUN;
    case Reason::recovered: return v1::ANCHOR_RECOVERED;
    case Reason::periodic: return v1::ANCHOR_PERIODIC;
  }
  return v1::ANCHOR_PERIODIC;
}

AudioAnchor::Reason from_proto(v1::AnchorReason reason) {
  using Reason = AudioAnchor::Reason;
  switch (reason) {
    case v1::ANCHOR_STARTED: return Reason::started;
    case v1::ANCHOR_ENDED: return Reason::ended;
    case v1::ANCHOR_STOPPED: return Reason::stopped;
    case v1::ANCHOR_PAUSED: return Reason::paused;
    case v1::ANCHOR_RESUMED: return Reason::resumed;
    case v1::ANCHOR_UNDERRUN: return Reason::underrun;
    case v1::ANCHOR_RECOVERED: return Reason::recovered;
    case v1::ANCHOR_PERIODIC: return Reason::periodic;
    default: return Reason::periodic;
  }
}

v1::AudioAnchor to_proto(const AudioAnchor& a) {
  v1::AudioAnchor m;
  m.set_server_time_ns(to_ns(a.server_time));
  m.set_utterance(a.utterance);
  m.set_position(a.position);
  m.set_rate_millihertz(a.rate_millihertz);
  m.set_state(to_proto(a.state));
  m.set_reason(to_proto(a.reason));
  return m;
}

AudioAnchor from_proto(const v1::AudioAnchor& m) {
  AudioAnchor a;
  a.server_time = from_ns(m.server_time_ns());
  a.utterance = m.utterance();
  a.position = m.position();
  a.rate_millihertz = m.rate_millihertz();
  a.state = from_proto(m.state());
  a.reason = from_proto(m.reason());
  return a;
}

}  // namespace avspeech
