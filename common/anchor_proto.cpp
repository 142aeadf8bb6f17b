#include "common/anchor_proto.hpp"

#include <array>

namespace avspeech {
namespace {
using Reason = AudioAnchor::Reason;
// Index: AudioAnchor::Reason.
constexpr std::array<v1::AnchorReason, 8> kReasons = {v1::ANCHOR_STARTED, v1::ANCHOR_ENDED,     v1::ANCHOR_STOPPED,
                                                      v1::ANCHOR_PAUSED,  v1::ANCHOR_RESUMED,   v1::ANCHOR_UNDERRUN,
                                                      v1::ANCHOR_RECOVERED, v1::ANCHOR_PERIODIC};
}  // namespace

v1::AudioAnchor to_proto(const AudioAnchor& a) {
  v1::AudioAnchor m;
  m.set_server_time_ns(to_ns(a.server_time));
  m.set_utterance(a.utterance);
  m.set_position(a.position);
  m.set_rate_millihertz(a.rate_millihertz);
  m.set_state(static_cast<v1::PlaybackState>(a.state));
  m.set_reason(kReasons[static_cast<std::size_t>(a.reason)]);
  return m;
}

AudioAnchor from_proto(const v1::AudioAnchor& m) {
  AudioAnchor a;
  a.server_time = from_ns(m.server_time_ns());
  a.utterance = m.utterance();
  a.position = m.position();
  a.rate_millihertz = m.rate_millihertz();
  a.state = m.state() >= v1::PLAYBACK_STOPPED && m.state() <= v1::PLAYBACK_STALLED ? static_cast<PlaybackState>(m.state())
                                                                                   : PlaybackState::stopped;
  a.reason = Reason::periodic;
  for (std::size_t i = 0; i < kReasons.size(); ++i)
    if (kReasons[i] == m.reason()) a.reason = static_cast<Reason>(i);
  return a;
}

}  // namespace avspeech
