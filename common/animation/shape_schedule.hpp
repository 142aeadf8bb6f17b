#pragma once
// Step 1 of the pipeline: the timeline's viseme segments around an audio position as a run
// of contiguous shapes in seconds, pauses and gaps as sil, the face at rest before the first
// and after the last segment. Only a bounded neighbourhood of segments is read (binary
// search), so each evaluation costs the same however long the utterance is.
#include <cstddef>
#include <vector>

#include "common/timeline.hpp"
#include "common/viseme.hpp"

namespace avspeech::animation {

// Start of the rest before the utterance and end of the rest after it.
inline constexpr double kForever = 1e9;

struct Shape {
  Viseme viseme = Viseme::sil;
  double start = 0;  // seconds of audio position: where the shape shows (the rules move it)
  double end = 0;
  double sound_start = 0;  // where its sound is, as the timeline gave it (the rules never move it)
  double sound_end = 0;
  double duration() const { return end - start; }
  bool endless() const { return start <= -kForever || end >= kForever; }
};

struct ShapeSchedule {
  std::vector<Shape> shapes;  // contiguous: shapes[i].end == shapes[i + 1].start
  // The shape holding t (the last one starting at or before t; the first when t is earlier).
  std::size_t index_at(double t) const;
  // Shapes [first, last) that overlap [from, to].
  std::pair<std::size_t, std::size_t> range(double from, double to) const;
};

// The shapes of `timeline` overlapping [from, to] (seconds), with `margin` more timeline
// segments on each side. nullptr or an empty timeline gives one endless sil shape.
ShapeSchedule gather_shapes(const UtteranceTimeline* timeline, double from, double to, std::size_t margin);

}  // namespace avspeech::animation
