#pragma once
// A virtual real-time audio device: consumes samples at its own rate (the nominal rate off
// by `drift_ppm`, as real crystals are), paced by the steady clock, and "plays" each frame
// `latency` after consuming it. Used where there is no sound card, and in tests, where its
// record of what was at the DAC when is the truth the audio clock is checked against.
#include <atomic>
#include <mutex>
#include <optional>
#include <ostream>
#include <thread>
#include <vector>

#include "common/speech_engine/audio/audio_sink.hpp"

namespace avspeech {

class VirtualSink final : public AudioSink {
 public:
  struct Options {
    int sample_rate = 22050;
    Nanoseconds latency = std::chrono::milliseconds(50);
    double drift_ppm = 0.0;
    Nanoseconds period = std::chrono::milliseconds(5);  // how often the device wakes
    bool keep_record = false;                           // remember what was heard when
  };

  explicit VirtualSink(Options options);
  ~VirtualSink() override;

  std::string description() const override;

  struct Heard {
    UtteranceId utterance = 0;  // 0 = silence
    SampleIndex position = 0;
  };
  // What was at the virtual DAC at t, from the device's own record (needs keep_record).
  std::optional<Heard> heard_at(ServerTime t) const;
  std::int64_t frames_played_by(ServerTime t) const;

  // The whole record as JSON lines, for measuring sync offline: first the device's timing
  // ({"start_ns","latency_ns","frames_per_second","sample_rate"}: device frame f is heard at
  // start_ns + latency_ns + f * 1e9 / frames_per_second), then one line per run of frames
  // ({"device_frame","frames","utterance","position"}; utterance 0 is silence).
  void write_record(std::ostream& out) const;

 private:
  void run();
  ServerTime dac_time_of(std::int64_t device_frame) const;

  const Options options_;
  const double true_rate_;  // frames per second of the device's own clock
  ServerTime start_;
  std::atomic<bool> stopping_{false};
  mutable std::mutex record_mutex_;
  std::vector<RenderedRun> record_;
  std::thread thread_;
};

}  // namespace avspeech
