#pragma once
// The voice's pitch (F0) and loudness, measured on the synthesized audio itself as it is
// produced, for the timeline's prosody track (what the faces' head motion follows). Pitch
// comes from aubio's detector (Debian's libaubio), loudness is the window's mean square.
//
// Frame k lies at sample k * hop and describes the window of `window` samples centred on it,
// so a frame is measured once the audio reaches window / 2 past it: ready_before() says how
// far the frames are final, and the engine releases no timeline past that.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/time.hpp"
#include "common/timeline.hpp"

namespace avspeech {

// data/speech/prosody.json; each key's reason is in its note.
struct ProsodySettings {
  double hop_ms = 0;
  double window_ms = 0;
  std::string method;  // aubio's pitch method: "yinfft", "yin", "yinfast", ...
  double min_f0_hz = 0, max_f0_hz = 0;
  double min_confidence = 0;
  double silence_db = 0;
  double loudness_floor_db = 0;
};

// Parses the settings' JSON (every key required); throws std::invalid_argument naming `name`
// and the key that is missing, unknown or out of range.
ProsodySettings prosody_settings_from(std::string_view json_text, const std::string& name);
// data/speech/prosody.json as it was built in (a constant, parsed on first use).
const ProsodySettings& shipped_prosody_settings();

class ProsodyTracker {
 public:
  // Throws std::invalid_argument when aubio cannot make the detector (an unknown method).
  ProsodyTracker(const ProsodySettings& settings, int sample_rate);
  ~ProsodyTracker();
  ProsodyTracker(const ProsodyTracker&) = delete;
  ProsodyTracker& operator=(const ProsodyTracker&) = delete;

  SampleIndex hop() const { return hop_; }
  SampleIndex window() const { return window_; }

  // Forgets the utterance: the next add() gives sample 0 of another (the detector is kept, so
  // that an engine need not plan its FFTs again for each utterance).
  void restart();
  // The utterance's next samples (its first call gives sample 0 on).
  void add(std::span<const std::int16_t> audio);
  // The audio ends after `end` samples (silence follows): measures every frame before `end`.
  void finish(SampleIndex end);
  // Every frame at a position before this is measured.
  SampleIndex ready_before() const { return measured_ * hop_; }
  // Hands over the measured frames at positions before `end`.
  std::vector<ProsodyFrame> take_before(SampleIndex end);

 private:
  struct Detector;
  void feed_block();
  void measure_frame();

  ProsodySettings settings_;
  int sample_rate_;
  SampleIndex hop_, window_;
  SampleIndex lead_blocks_;   // blocks fed before frame 0's window ends (its first padded with silence)
  std::unique_ptr<Detector> detector_;
  std::vector<float> block_;  // the block being filled, in [-1, 1)
  std::vector<float> recent_; // the last `window_` samples fed, oldest first
  SampleIndex blocks_fed_ = 0;
  SampleIndex measured_ = 0;  // frames measured so far
  std::vector<ProsodyFrame> frames_;  // measured, not yet taken
};

}  // namespace avspeech
