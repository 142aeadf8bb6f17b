#pragma once
// With a transcript: the phonemes of the incoming audio are eSpeak NG's rendition of the same
// text (reference_rendition.hpp), warped onto it by dynamic time warping of spectral features
// (MFCCs), online, and each boundary then refined on the incoming audio's own landmarks
// (closures, releases, onsets). The method of aeneas and echogarden, done within the
// look-ahead rather than over the whole file.
//
// Features (mfcc_features.hpp), per 5 ms frame: cepstra c1..c12 less their mean over the
// speech so far and scaled to the reference's spread (cepstral mean and variance
// normalisation: another voice, another microphone), their deltas, the level's delta, and the
// level below the loudest so far (silence against speech). The reference gets an optional
// pause between each two words that it runs together: a speaker pauses there, eSpeak NG often
// does not; where the incoming speaker does, a pause is handed out. The warp (online_dtw.hpp)
// is decided `hold` behind the newest audio. A second rendition with a woman's voice variant,
// row for row the same (alternate_variant), takes the first's place in the comparison once the
// incoming voice's first voiced 100 ms have a median pitch above alternate_above_hz: a woman's
// spectrum is far from eSpeak NG's male en-us, whatever the normalisation. A boundary warped
// onto the incoming audio then moves, within refine_ms, to its kind of landmark on it:
//   - into a pause, out of one: where the level falls to (rises above) the pause's floor;
//   - into a stop or a fricative, or from a vowel into a nasal: where the level's fall has
//     (nearly) ended (the closure; the end of the voicing's formants: fall_fraction); a stop's
//     release: where it starts to rise;
//   - out of a stop or a fricative into a vowel or glide: where the voicing's band rises; out
//     of a nasal: where the level rises;
//   - from a vowel into a liquid or glide: where the spectrum starts moving toward it; other
//     sonorants gliding into each other: the spectral midpoint;
//   - a stop after a pause: none (its closure is as silent as the pause).
// Every decision depends on positions in the audio alone, never on how it was cut into
// pieces. The tunables are in data/speech/transcript-alignment.json, each with its reason.
#include <filesystem>
#include <string>
#include <memory>

#include "common/speech_engine/listen/phoneme_finder.hpp"
#include "common/speech_engine/listen/reference_rendition.hpp"

namespace avspeech {

// data/speech/transcript-alignment.json's values (its "why" entries give each one's reason).
struct TranscriptAlignmentTunables {
  // The reference: eSpeak NG's variant for its second rendition ("" for none).
  std::string alternate_variant;
  double alternate_above_hz = 0;   // the incoming median pitch above which it is compared with
  double alternate_voiced_ms = 0;  // over this much of its first voiced audio
  // Features.
  double window_ms = 0, hop_ms = 0;
  int filters = 0, coefficients = 0;
  double low_hz = 0, high_hz = 0;
  double floor_below_loudest_db = 0, min_floor_db = 0;
  int delta_frames = 0;
  double cepstrum_weight = 0, delta_weight = 0, level_delta_weight = 0, level_weight = 0;
  double level_range_db = 0;     // levels further below the loudest count as that far
  double silence_db = 0;         // frames quieter than the loudest less this are silent
  double loudest_prior_below_db = 0;  // the incoming loudest before its speech: the reference's less this
  double speech_level_db = 0;    // frames louder than the loudest less this are speech (for the means)
  double mean_prior_frames = 0;  // the reference's mean counts as this many frames of the incoming's
  double variance_normalisation = 0;  // 1: the incoming cepstra scaled to the reference's spread
  // The warp.
  double reach_ms = 0;
  int max_rows_per_column = 0;
  double hold_cost = 0, skip_cost = 0;
  double optional_pause_min_ms = 0;  // an incoming pause between words shorter than this is none
  // The refinement.
  double refine_ms = 0;       // how far a boundary may move
  double landmark_span_ms = 0;  // the level either side of a point is its mean over this
  double landmark_min_db = 0;   // a level change smaller than this is no landmark
  double landmark_fraction = 0; // a rise starts where it has gone this far (0.5: its middle)
  double fall_fraction = 0;     // a fall is placed where it has gone this far (0.5: its middle; above: toward its end)
  double landmark_distance_db_per_ms = 0;  // a landmark further from the warped point must be larger by this
  double midpoint_ms = 0;      // a glide's two sounds are their spectra this far either side
  double approach_fraction = 0;  // a glide starts where its distance from what it glides to has fallen by this share
  double pause_floor_ms = 0;   // a pause's floor: its lowest level within this of the boundary
  double pause_margin_db = 0;  // speech starts (ends) where the level rises above (falls to) its floor plus this
  double min_phoneme_ms = 0;
  double release_wait_ms = 0;  // a stop's release not warped this long after its closure starts is taken as its reference's
  // Mismatch.
  double mismatch_contrast = 0;      // contrast() above this: other words
  double mismatch_disagreement = 0;  // disagreement() above this: other words
  double mismatch_min_ms = 0;    // of incoming speech before a verdict
};

class TranscriptAligner final : public PhonemeFinder {
 public:
  // Options{} (no tunables loaded, window_ms 0) stands for the shipped ones: the aligner loads
  // data/speech/transcript-alignment.json (find_data_file), its hold_ms too.
  struct Options {
    // How much audio past a point the warp looks at before the point is final (hold_ms). The
    // audio utterance's look-ahead must be at least look_ahead(), which adds the rest.
    SampleIndex hold = 0;
    TranscriptAlignmentTunables tunables;
    // data/speech/transcript-alignment.json (or another file like it), for audio at
    // `sample_rate`. Throws std::invalid_argument naming a missing or out-of-range value.
    static Options load(const std::filesystem::path& file, int sample_rate);
  };
  TranscriptAligner(ReferenceRendition reference, Options options);
  ~TranscriptAligner() override;

  void add(std::span<const std::int16_t> audio) override;
  void take(std::vector<EngineEvent>& out) override;
  SampleIndex settled() const override;
  void skip_to(SampleIndex until) override;
  void finish(SampleIndex end) override;

  // How well the audio matches the transcript so far: the warp path's mean feature distance
  // per frame; over the speech, that distance against each frame's nearest reference rows
  // (online_dtw.hpp, speech_contrast), and the share of frames where the cheapest path
  // disagreed with the one fixed; and whether they say the transcript is not what is spoken
  // (either above its mismatch_ threshold, after mismatch_min_ms of speech).
  double mean_distance() const;
  double contrast() const;
  double disagreement() const;
  bool mismatched() const;

  // How far behind the newest audio settled() stays, at most, while the audio flows: the hold
  // (in whole frames), the features' own delay (half a window, the deltas' frames), the wait
  // for a stop's release or an optional pause's verdict, and refine_ms (244 ms with the
  // shipped tunables). The audio utterance's look-ahead must be at least this.
  SampleIndex look_ahead() const;
  // Cell costs the warp computed (for CPU figures).
  std::uint64_t cells_computed() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace avspeech
