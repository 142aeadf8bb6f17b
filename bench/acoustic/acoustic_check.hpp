#pragma once
// The project's own check of a timeline against its audio, independent of eSpeak NG's
// marks: for each boundary the timeline puts between two phonemes, find in the recording
// the change that boundary should be (by the classes of the two sounds, from their IPA: a
// level change in a band, or where the spectrum's shape starts to move between two voiced
// sounds), in a window fixed around the boundary, and measure timeline - landmark. And at frame level: the mouth a motion model drew
// against the loudness of the recording (lips shut on a sounding vowel, bilabials that
// never shut, closures complete before the sound stops).
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bench/acoustic/band_levels.hpp"
#include "bench/acoustic/spectral_shape.hpp"
#include "common/timeline.hpp"

namespace avspeech::acoustic {

// liquid: a glide or approximant (w j ɹ ʁ ...), made without contact; lateral: a lateral,
// tap or trill (l ɭ ɾ r ...), whose tongue touches the palate or ridge. Both are reported as
// "liquid/glide", but their landmarks differ (acoustic_check.cpp).
enum class SoundClass { pause, vowel, stop, nasal, liquid, lateral, fricative, other };
// By the phoneme's IPA (its first symbol; affricates are stops): the check's own table.
SoundClass classify(std::string_view ipa);

struct BoundaryOffset {
  std::string measured;  // "stop closure", "vowel after nasal", ...
  std::string ipa;       // the phoneme the boundary starts (for the log)
  double timeline = 0;   // seconds
  std::optional<double> landmark;  // nullopt: no change of that kind found near it
  double offset_ms() const { return landmark ? (timeline - *landmark) * 1000 : 0; }
};

// Every boundary of `timeline` the check knows how to measure.
std::vector<BoundaryOffset> measure_boundaries(const BandLevels& levels, const SpectralShape& shape,
                                              const UtteranceTimeline& timeline);

// The classes in report order.
const std::vector<std::string>& measured_classes();

struct PoseFrame {
  double seconds = 0;
  double lip_closure = 0;
};
// `avspeech render --poses` output as a table: its columns' names and each line's fields
// (lines of another count of fields left out); throws std::runtime_error when it is empty.
struct PoseTable {
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> rows;
};
PoseTable read_pose_table(const std::string& path);
// The same, its time and lip_closure columns; throws std::runtime_error when it has no lip_closure column.
std::vector<PoseFrame> read_poses(const std::string& path);

struct LipReport {
  int vowel_frames = 0;        // frames inside a vowel while it sounds (within 15 dB of its peak)
  int shut_on_vowel = 0;       // ... with the lips shut (lip_closure >= 0.8)
  int bilabials = 0;           // p b m
  int never_shut = 0;          // ... with no frame fully shut (>= 0.95) during their closure
  int shut_before_silence = 0; // p b fully shut on a frame still within 15 dB of the vowel before
  std::vector<std::string> problems;  // one line each, for the log
};
LipReport check_lips(const BandLevels& levels, const UtteranceTimeline& timeline, const std::vector<PoseFrame>& frames);

}  // namespace avspeech::acoustic
