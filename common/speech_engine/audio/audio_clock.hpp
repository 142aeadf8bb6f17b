#pragma once
// The audio clock: which sample of which utterance is at the DAC at server time t. It reads
// the callback's events (DAC times from the device itself), estimates the device's true
// rate from them, and issues an anchor on every discontinuity and at least once a second.
// Not thread-safe: one thread polls it and answers from it.
#include <deque>
#include <limits>
#include <optional>
#include <vector>

#include "common/audio_anchor.hpp"
#include "common/speech_engine/audio/audio_renderer.hpp"

namespace avspeech {

class AudioClock {
 public:
  AudioClock(AudioRenderer& renderer, int nominal_rate);

  // Latency after the device that the device does not know of (an HDMI sink, a Bluetooth
  // speaker): every DAC time this clock issues moves this much later, so every display
  // shifts its face by it and events wait for it. Set before the first poll.
  void set_extra_output_latency(Nanoseconds extra) { extra_latency_ = extra; }
  Nanoseconds extra_output_latency() const { return extra_latency_; }

  // Drains the renderer's events; returns the anchors issued since the last call, oldest
  // first. Call it often (every few ms to 100 ms); `now` decides when a periodic anchor is due.
  std::vector<AudioAnchor> poll(ServerTime now = server_now());

  using Reading = AudioReading;
  // Uses the newest anchor at or before t: anchors are issued for DAC times that may
  // still lie in the future (the device's output latency).
  Reading at(ServerTime t) const { return history_.at(t); }

  std::optional<AudioAnchor> latest() const;
  double rate_hz() const { return rate_hz_; }

 private:
  struct Tick { std::int64_t dac_ns, device_frame; };
  void add_tick(const PlaybackEvent& e);
  std::int64_t time_of_frame(std::int64_t device_frame, std::int64_t raw_dac_ns) const;
  // When a frame is heard: the device's DAC time plus the extra latency.
  std::int64_t heard_at(std::int64_t device_frame, std::int64_t raw_dac_ns) const;
  void issue(const PlaybackEvent& e, AudioAnchor::Reason reason, ServerTime now, std::vector<AudioAnchor>& out);
  void continue_previous_line(AudioAnchor& a) const;
  void stop_where_previous_line_arrives(AudioAnchor& a, ServerTime now) const;

  AudioRenderer& renderer_;
  const double nominal_rate_;
  double rate_hz_;
  std::deque<Tick> ticks_;  // the rate window
  // Line fitted through the window: time = base_ns + (frame - base_frame) * ns_per_frame.
  bool fitted_ = false;
  std::int64_t base_ns_ = 0, base_frame_ = 0;
  double ns_per_frame_ = 0;
  std::optional<PlaybackEvent> last_tick_;
  bool anchor_now_ = false;  // the device's timing jumped: anchor anew at the next poll
  std::int64_t last_event_heard_ns_ = std::numeric_limits<std::int64_t>::min();  // its frame's time, before any move
  AnchorHistory history_;
  Nanoseconds extra_latency_{0};
};

}  // namespace avspeech
