#include "common/audio_anchor.hpp"

#include <algorithm>

namespace avspeech {

const char* reason_name(AudioAnchor::Reason reason) {
  static constexpr const char* names[] = {"started", "ended",     "stopped",   "paused",
                                          "resumed", "underrun", "recovered", "periodic"};
  return names[static_cast<int>(reason)];
}

const char* state_name(PlaybackState state) {
  static constexpr const char* names[] = {"stopped", "playing", "paused", "stalled"};
  return names[static_cast<int>(state)];
}

void AnchorHistory::add(const AudioAnchor& anchor) {
  auto at = std::upper_bound(anchors_.begin(), anchors_.end(), anchor.server_time,
                             [](ServerTime t, const AudioAnchor& a) { return t < a.server_time; });
  anchors_.insert(at, anchor);
  while (anchors_.size() > capacity_) anchors_.pop_front();
}

AudioReading AnchorHistory::at(ServerTime t) const {
  for (auto it = anchors_.rbegin(); it != anchors_.rend(); ++it)
    if (it->server_time <= t) return {it->utterance, it->position_at(t), it->state, it->server_time};
  return {};
}

}  // namespace avspeech
