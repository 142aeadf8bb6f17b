#pragma once
// A calibration "utterance": silence with a short, sharp click every interval, generated
// here (not by eSpeak NG) so that its first sample is known exactly. Its timeline is silence
// (one pause phoneme and sil viseme per click) with a mark at each click's first sample;
// displays flash on those marks and a person compares flash and click by eye and ear. The
// speech engine plays it as a ready-made utterance (SpeechEngine::enqueue_generated), so
// the clicks take their turn in the queue and are cancelled like speech.
#include <chrono>
#include <cstdint>
#include <span>

#include "common/timeline.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech {

// The click's sound and the track's defaults and limits (avspeechd's --calibration-* options).
struct ClickTrackOptions {
  std::chrono::milliseconds click_length{4};
  double click_hz = 2000;           // the tone inside the click's decaying envelope
  double click_volume = 0.8;        // peak, as a fraction of full scale
  std::chrono::milliseconds lead_in{500};  // silence before the first click
  std::uint32_t default_clicks = 10;
  std::chrono::milliseconds default_interval{1000};
  std::uint32_t max_clicks = 600;
  std::chrono::milliseconds min_interval{200};
  std::chrono::milliseconds max_interval{10000};
};

class ClickTrack final : public UtteranceSource {
 public:
  // Throws std::invalid_argument when clicks or interval are outside the options' limits
  // (0 means the default).
  ClickTrack(const ClickTrackOptions& options, std::uint32_t clicks, std::chrono::milliseconds interval,
             int sample_rate);

  int sample_rate() const override { return sample_rate_; }
  SampleIndex length() const { return length_; }
  std::uint32_t clicks() const { return clicks_; }
  SampleIndex click_at(std::uint32_t k) const { return first_click_ + k * interval_; }
  // The whole timeline, final, as one chunk.
  TimelineChunk timeline() const;
  TimelineChunk next_timeline() override { return timeline(); }  // final: asked for once
  // Samples [from, from + out.size()) of the track.
  void fill(SampleIndex from, std::span<std::int16_t> out) override;

 private:
  std::int16_t click_sample(SampleIndex offset) const;  // offset into one click

  int sample_rate_;
  std::uint32_t clicks_;
  SampleIndex interval_, first_click_, click_samples_, length_;
  double radians_per_sample_, amplitude_, decay_per_sample_;
};

}  // namespace avspeech
