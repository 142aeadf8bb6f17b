#pragma once
// What the face's life is a function of: the shared clock, the server's seed and what is
// being heard. Every display of one server is given the same moment for the same instant
// (within its clock's error), so every display shows the same head, gaze and blink.
#include <cstdint>

#include "common/timeline.hpp"

namespace avspeech::life {

struct LifeMoment {
  double server_seconds = 0;  // the server's clock, as the display estimates it
  std::uint64_t seed = 0;     // the server's life seed (its welcome)
  const UtteranceTimeline* timeline = nullptr;  // the utterance being heard, if any
  double position = 0;        // ... and where in it, in samples

  bool speaking() const { return timeline != nullptr; }
  // Seconds into the utterance.
  double seconds_in() const { return timeline ? position / timeline->sample_rate() : 0.0; }
  // When the utterance started, on the server's clock.
  double utterance_start() const { return server_seconds - seconds_in(); }
};

}  // namespace avspeech::life
