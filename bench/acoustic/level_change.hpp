#pragma once
// Where a level changes: the landmark the acoustic check compares a timeline boundary with.
// The level of one band (1 ms frames) over a window is fitted with flat - ramp - flat
// (least squares over every ramp start and end); a rise's landmark is where its ramp
// starts, a fall's where its ramp ends: where a sound starts, and where the sound before a
// quieter one has stopped. A gradual change (an onset transition) is found at its start.
// The analysis window smears a change; part of that is taken off (level_change.cpp).
#include <optional>

#include "bench/acoustic/band_levels.hpp"

namespace avspeech::acoustic {

enum class Change { rise, fall };

struct LevelChange {
  double landmark = 0;  // seconds
  double ramp_start = 0, ramp_end = 0;  // the fitted ramp, smear removed
  double before_db = 0, after_db = 0;
};

// Which level the fit sees: the 10 ms window's, or (between two voiced sounds, whose 10 ms
// level swings with each glottal pulse) its mean over a glottal period (band_levels.hpp).
enum class Level { windowed, per_period };

// The largest change of `direction` within [from, to] (seconds) by at least `min_db`.
std::optional<LevelChange> find_change(const BandLevels& levels, Band band, Change direction, double from, double to,
                                       double min_db, Level level = Level::windowed);

// Where the first fall in [from, the end of `fall`'s ramp] ends: once the level has fallen
// by `min_db` below the highest it reached after `from` (per period: after the first
// periodic frame from `from`), its lowest before it rises again by
// at least kOpeningDb (smear taken off as find_change does); with no such rise, `fall`'s own
// landmark. A trill touches several times, 20-30 ms apart, and the best single ramp may be
// any contact's fall, or run from the first across the opening to the next.
inline constexpr double kOpeningDb = 3;
double end_of_first_fall(const BandLevels& levels, Band band, double from, const LevelChange& fall, double min_db,
                         Level level);
}  // namespace avspeech::acoustic
