#pragma once
// The voice's pitch as the head follows it, read from the timeline's prosody track: in
// semitones (above 100 Hz), smoothed, against the voice's own recent mean, and the pitch
// accents (a vowel whose pitch peak stands out) that nods fall on.
#include <optional>
#include <vector>

#include "common/timeline.hpp"

namespace avspeech::life {

double semitones(double hz);

// The voice's recent mean pitch before `position`: voiced frames weighted by a gamma kernel
// u e^-u of their distance u in units of `tau` samples, so that a frame enters with no weight
// and weighs most `tau` back (the mean never jumps). `weight` is the kernel's weight on
// voiced frames (a voice heard throughout weighs tau / hop); nullopt when none is voiced.
struct VoiceMean {
  double semitones = 0;
  double weight = 0;
};
std::optional<VoiceMean> mean_pitch_before(const UtteranceTimeline& t, double position, double tau);

// The pitch about `position`, averaged over the voiced frames with a Gaussian of `sigma`
// samples; `voicing` is the share of that Gaussian's weight on voiced frames (0 in silence).
struct SmoothedPitch {
  double semitones = 0;
  double voicing = 0;
};
SmoothedPitch smoothed_pitch(const UtteranceTimeline& t, double position, double sigma);

// A vowel's highest voiced frame: where and how high.
struct PitchPeak {
  SampleIndex position = 0;
  double semitones = 0;
};
std::optional<PitchPeak> vowel_peak(const UtteranceTimeline& t, const PhonemeSegment& vowel);

bool is_vowel(const UtteranceTimeline& t, std::size_t phoneme_index);

}  // namespace avspeech::life
