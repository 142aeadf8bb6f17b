#include "bench/acoustic/acoustic_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bench/acoustic/level_change.hpp"
#include "bench/acoustic/spectral_transition.hpp"

namespace avspeech::acoustic {
namespace {

bool starts_with_any(std::string_view ipa, std::initializer_list<std::string_view> symbols) {
  return std::any_of(symbols.begin(), symbols.end(), [&](std::string_view s) { return ipa.starts_with(s); });
}

constexpr double kShut = 0.8;       // lip_closure from which the lips count as shut
constexpr double kFullyShut = 0.95;
constexpr double kSoundingDb = 15;  // a vowel sounds while within this of its peak
constexpr double kMinChangeDb = 6;  // a landmark is a level change of at least this
constexpr double kMinShapeChangeDb = 3;  // ... or a change of the spectrum's shape (RMS over its bands)

double ms(double seconds) { return seconds * 1000; }

bool bilabial_at(const std::vector<PhonemeSegment>& ph, std::size_t i) {
  const std::string& ipa = ph[i].ipa;
  return ipa.starts_with("p") || ipa.starts_with("b") || ipa.starts_with("m");
}

// The run of voiced frames within [from, to] that overlaps [middle, to] most. Voiced: the
// voicing band's envelope (its maximum within 6 ms, about a pitch period: a 10 ms window's
// level dips by 10-15 dB between glottal pulses) within kVoicedDb of its peak in the window.
std::pair<double, double> voiced_stretch(const BandLevels& levels, double from, double to, double middle) {
  constexpr double kVoicedDb = 25, kEnvelope = 0.006;
  const double hop = BandLevels::kHopSeconds;
  const auto envelope = [&](double t) {
    double e = -1e9;
    for (double u = t - kEnvelope; u <= t + kEnvelope + 1e-9; u += hop) e = std::max(e, levels.at(Band::low, u));
    return e;
  };
  double peak = -1e9;
  for (double t = from; t <= to; t += hop) peak = std::max(peak, envelope(t));
  const auto voiced = [&](double t) { return envelope(t) >= peak - kVoicedDb; };
  std::pair<double, double> best{from, to};
  double best_overlap = -1;
  for (double t = from; t <= to;) {
    if (!voiced(t)) {
      t += hop;
      continue;
    }
    const double start = t;
    while (t <= to && voiced(t)) t += hop;
    const double overlap = std::min(t, to) - std::max(start, middle);
    if (overlap > best_overlap) {
      best_overlap = overlap;
      best = {start, t - hop};
    }
  }
  return best;
}

}  // namespace

SoundClass classify(std::string_view ipa) {
  if (ipa.empty()) return SoundClass::pause;
  if (starts_with_any(ipa, {"a", "e", "i", "o", "u", "y", "æ", "ɑ", "ɒ", "ɐ", "ʌ", "ɔ", "ə", "ɚ", "ɛ", "ɜ", "ɝ", "ɪ",
                            "ɨ", "ʊ", "ʉ", "ɯ", "ø", "œ", "ɵ", "ɤ", "ᵻ", "ɘ", "ɞ", "ɶ", "ä"}))
    return SoundClass::vowel;
  if (starts_with_any(ipa, {"p", "b", "t", "d", "k", "ɡ", "g", "c", "ɟ", "q", "ʈ", "ɖ", "ʔ"})) return SoundClass::stop;
  if (starts_with_any(ipa, {"m", "n", "ŋ", "ɲ", "ɳ", "ɴ", "ɱ"})) return SoundClass::nasal;
  if (starts_with_any(ipa, {"l", "ɫ", "ɭ", "ʎ", "r", "ɾ", "ʀ"})) return SoundClass::lateral;
  if (starts_with_any(ipa, {"ɹ", "ʁ", "ɻ", "w", "j", "ɥ", "ɰ", "ʋ"}))
    return SoundClass::liquid;
  if (starts_with_any(ipa, {"f", "v", "θ", "ð", "s", "z", "ʃ", "ʒ", "ç", "x", "ɣ", "χ", "h", "ɦ", "β", "ɸ", "ʂ", "ʐ", "ɕ",
                            "ʑ", "ʝ"}))
    return SoundClass::fricative;
  return SoundClass::other;
}

const std::vector<std::string>& measured_classes() {
  static const std::vector<std::string> classes = {
      "stop closure", "stop release", "nasal", "liquid/glide", "fricative", "vowel after stop",
      "vowel after nasal", "vowel after liquid/glide", "vowel after fricative", "pause"};
  return classes;
}

namespace {

// What each boundary is in the sound, by the classes of the two sounds alone, and the window
// searched for it: fixed around the boundary (`before` and `after` it, seconds), so that
// nothing else the timeline says (its other boundaries, a stop's release, the sounds'
// lengths) moves it, and a boundary placed wrong by up to the reach is found wrong by as
// much. docs/benchmarks.md says why each is the point the mouth must follow.
// A consonant starts where its constriction is complete (a level's fall, where it ends; a
// formant transition, where it arrives), a vowel where the sound before it is released (a
// rise, or a transition, where it starts).
struct Landmark {
  const char* measured;
  std::optional<Band> band;  // a level change in this band; none: a change of the spectrum's shape
  Change change;             // rise: where it starts; fall: where it ends (the shape: where it arrives)
  double before, after;
  // Between two voiced sounds (a vowel and a nasal, lateral, tap or trill), whose level in a
  // 10 ms window swings by up to 14 dB with each glottal pulse: the level per glottal period.
  Level level = Level::windowed;
  bool first_fall = false;  // a fall's landmark is where its first fall ends (end_of_first_fall)
};
// The sound before stops: the whole level's fall, where it ends.
constexpr Landmark kStopClosure{"stop closure", Band::all, Change::fall, 0.040, 0.040};
// The burst: the high band's rise, where it starts.
constexpr Landmark kStopRelease{"stop release", Band::high, Change::rise, 0.025, 0.025};
// The murmur: the formants' level falls (the nasal tract takes over), where the fall ends.
constexpr Landmark kNasal{"nasal", Band::mid, Change::fall, 0.040, 0.040, Level::per_period};
// A glide or approximant (no contact) is complete where the formants arrive at its own: the
// end of the vowel's transition toward it (it may be as short as 15 ms: the move out of it
// can start 15 ms after its boundary).
constexpr Landmark kLiquid{"liquid/glide", std::nullopt, Change::fall, 0.040, 0.025};
// A lateral, tap or trill is complete where the tongue touches: an abrupt consonantal
// landmark (Stevens, Acoustic Phonetics, 1998, ch. 9; Liu 1996), the formants' level falling
// as the side channel or the contact takes over, like a nasal's murmur (ru "ə r": 64 to 47
// dB between 11,102.5 and 11,105 ms). Its spectrum is no steady shape to arrive at: a trill
// alternates contact and opening every 20-30 ms, and a lateral's formants jump at the contact.
constexpr Landmark kLateral{"liquid/glide", Band::mid, Change::fall, 0.040, 0.025, Level::per_period};
// A trill touches several times: complete at its first contact, where the formants' level
// first falls (ru "a r" at 14,861.5 ms: 68 to 53 dB at 14,861-14,867, open at 53, the second
// contact at 40 dB from 14,882; the one ramp fitted ran from the first fall to the second.
// "ɨ r" at 11,104.4: 59.5 to 44 dB at 11,092-11,105, open at 52-55, 37 dB at 11,125, and the
// fit took the second contact's fall alone).
constexpr Landmark kTrill{"liquid/glide", Band::mid, Change::fall, 0.040, 0.025, Level::per_period, true};
// Frication taking over: after a vowel, the high band's share of the level rises...
constexpr Landmark kFricativeAfterVowel{"fricative", Band::high_share, Change::rise, 0.040, 0.020};
// ... after silence or a stop's release, the high band itself.
constexpr Landmark kFricative{"fricative", Band::high, Change::rise, 0.040, 0.020};
// The voice: the whole level rises, where it starts; searched from 15 ms before, as a stop's
// burst comes 14.5 ms or more before the vowel (eSpeak NG, six languages) and is a rise of
// its own.
constexpr Landmark kVowelAfterStop{"vowel after stop", Band::all, Change::rise, 0.015, 0.040};
// Out of the murmur, the formants' level rises, where it starts.
constexpr Landmark kVowelAfterNasal{"vowel after nasal", Band::mid, Change::rise, 0.040, 0.025, Level::per_period};
// The formants start moving from the liquid or glide toward the vowel, where the level
// hardly changes; up to 35 ms after (a short vowel's own end is a larger change). Out of a
// lateral, tap or trill too: eSpeak NG releases its contact gradually, with no abrupt rise
// (fr "a l ɛ": the formants' level climbs from 47 to 66 dB between 1,795 and 1,845 ms, F1
// 400 to 500 Hz at 1,822), so the onset of the move toward the vowel is its start.
constexpr Landmark kVowelAfterLiquid{"vowel after liquid/glide", std::nullopt, Change::rise, 0.025, 0.035};
// The voice after a voiced fricative, which voices through: the whole level rises as the
// frication gives way, where the rise starts.
constexpr Landmark kVowelAfterFricative{"vowel after fricative", Band::all, Change::rise, 0.040, 0.040};
// After a voiceless one, where the voice starts exciting the formants: their level rises,
// where it starts (as out of a nasal). The whole level need not rise there: es "s e", the s
// is 62-65 dB and the e's first periods 62-66 dB, and the whole level's rise found was the
// vowel's own crescendo, 22 ms after its formants appear (800-3500 Hz: 45 to 53 dB within
// 2.5 ms, where the s's 3-4.4 kHz peaks give way to 500, 1800, 2400 Hz). Not the voicing
// band: an open vowel's F1 lies above it (fr "f a", 800 Hz), and eSpeak NG's voiceless
// fricatives can carry 50 dB below 400 Hz, so that rise came 26 ms late.
constexpr Landmark kVowelAfterVoicelessFricative{"vowel after fricative", Band::mid, Change::rise, 0.040, 0.040};

bool voiceless_fricative(std::string_view ipa) {
  return starts_with_any(ipa, {"f", "θ", "s", "ʃ", "ç", "x", "χ", "h", "ɸ", "ʂ", "ɕ"});
}
// The sound stops: the whole level's fall, where it ends.
constexpr Landmark kPause{"pause", Band::all, Change::fall, 0.040, 0.040};

const Landmark* landmark_of(std::string_view before, std::string_view after) {
  const SoundClass a = classify(before), b = classify(after);
  switch (b) {
    case SoundClass::stop: return a != SoundClass::pause ? &kStopClosure : nullptr;
    case SoundClass::nasal: return a == SoundClass::vowel ? &kNasal : nullptr;
    case SoundClass::liquid: return a == SoundClass::vowel ? &kLiquid : nullptr;
    case SoundClass::lateral:
      if (a != SoundClass::vowel) return nullptr;
      return starts_with_any(after, {"r", "ʀ"}) ? &kTrill : &kLateral;
    case SoundClass::fricative:
      if (a == SoundClass::vowel) return &kFricativeAfterVowel;
      return a == SoundClass::pause || a == SoundClass::stop ? &kFricative : nullptr;
    case SoundClass::vowel:
      switch (a) {
        case SoundClass::stop: return &kVowelAfterStop;
        case SoundClass::nasal: return &kVowelAfterNasal;
        case SoundClass::liquid:
        case SoundClass::lateral: return &kVowelAfterLiquid;
        case SoundClass::fricative:
          return voiceless_fricative(before) ? &kVowelAfterVoicelessFricative : &kVowelAfterFricative;
        default: return nullptr;
      }
    case SoundClass::pause: return a != SoundClass::pause ? &kPause : nullptr;
    default: return nullptr;
  }
}

}  // namespace

std::vector<BoundaryOffset> measure_boundaries(const BandLevels& levels, const SpectralShape& shape,
                                              const UtteranceTimeline& timeline) {
  const auto& ph = timeline.phonemes();
  const double rate = timeline.sample_rate();
  const auto sec = [&](SampleIndex s) { return static_cast<double>(s) / rate; };
  std::vector<BoundaryOffset> out;
  const auto measure = [&](const Landmark& l, const std::string& ipa, double t) {
    std::optional<double> found;
    if (l.band) {
      if (const auto change = find_change(levels, *l.band, l.change, t - l.before, t + l.after, kMinChangeDb, l.level))
        found = l.first_fall ? end_of_first_fall(levels, *l.band, t - l.before, *change, kMinChangeDb, l.level)
                             : change->landmark;
    } else {
      // A formant transition is a change between two voiced sounds: the fit sees only the
      // voiced stretch of the window that holds most of the part after the boundary (a
      // stop's closure and burst before a short liquid, "tɹuː", are changes of their own).
      const auto [lo, hi] = voiced_stretch(levels, t - l.before, t + l.after, t);
      if (const auto transition = find_transition(shape, lo, hi, kMinShapeChangeDb)) {
        // A ramp that runs into the edge of a window voiced up to that edge has no start (or
        // end) inside the window: the shape was already moving there (eSpeak NG's liquids and
        // glides move all through: fr "a l ɛ" climbs from 1,795 to 1,845 ms with no flat
        // part), and the edge found is the window's, not the sound's. Unseen: counted as
        // missed, not as an offset of the window's length. A stretch that starts later
        // starts at the voice's onset, where the transition may start (a devoiced liquid).
        constexpr double kEdge = 0.0015;
        const bool open_start = transition->onset <= lo + kEdge && lo <= t - l.before + kEdge;
        const bool open_end = transition->end >= hi - kEdge && hi >= t + l.after - kEdge;
        if (l.change == Change::rise && !open_start) found = transition->onset;
        if (l.change == Change::fall && !open_end) found = transition->end;
      }
    }
    out.push_back({l.measured, ipa, t, found});
  };
  for (std::size_t i = 1; i < ph.size(); ++i) {
    const PhonemeSegment& prev = ph[i - 1];
    const PhonemeSegment& cur = ph[i];
    if (prev.end() != cur.start) continue;  // a gap: no boundary between the two
    const SoundClass b = classify(cur.ipa);
    if (b == SoundClass::pause && cur.duration == 0) continue;
    if (const Landmark* l = landmark_of(prev.ipa, cur.ipa)) measure(*l, cur.ipa, sec(cur.start));
    if (b == SoundClass::stop && cur.closure > 0 && cur.closure < cur.duration)
      measure(kStopRelease, cur.ipa, sec(cur.release()));
  }
  return out;
}

PoseTable read_pose_table(const std::string& path) {
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header)) throw std::runtime_error(path + ": empty");
  PoseTable table;
  std::istringstream h(header.substr(header.find_first_not_of("# ")));
  for (std::string name; std::getline(h, name, '\t');) table.names.push_back(name);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::istringstream l(line);
    for (std::string f; std::getline(l, f, '\t');) fields.push_back(f);
    if (fields.size() == table.names.size()) table.rows.push_back(std::move(fields));
  }
  return table;
}

std::vector<PoseFrame> read_poses(const std::string& path) {
  const PoseTable table = read_pose_table(path);
  const auto column = std::find(table.names.begin(), table.names.end(), "lip_closure");
  if (column == table.names.end()) throw std::runtime_error(path + ": no lip_closure column");
  const auto index = static_cast<std::size_t>(column - table.names.begin());
  std::vector<PoseFrame> frames;
  for (const auto& fields : table.rows) frames.push_back({std::stod(fields[0]), std::stod(fields[index])});
  return frames;
}

LipReport check_lips(const BandLevels& levels, const UtteranceTimeline& timeline, const std::vector<PoseFrame>& frames) {
  LipReport r;
  const auto& ph = timeline.phonemes();
  const double rate = timeline.sample_rate();
  const auto sec = [&](SampleIndex s) { return static_cast<double>(s) / rate; };
  const auto peak = [&](double from, double to) {
    double p = -1e9;
    for (double t = from; t < to; t += BandLevels::kHopSeconds) p = std::max(p, levels.at(Band::all, t));
    return p;
  };
  const auto frames_in = [&](double from, double to) {
    const auto lo = std::lower_bound(frames.begin(), frames.end(), from,
                                     [](const PoseFrame& f, double t) { return f.seconds < t; });
    const auto hi = std::lower_bound(lo, frames.end(), to, [](const PoseFrame& f, double t) { return f.seconds < t; });
    return std::pair{lo, hi};
  };
  std::ostringstream line;
  for (std::size_t i = 0; i < ph.size(); ++i) {
    const PhonemeSegment& p = ph[i];
    const double start = sec(p.start), end = sec(p.end());
    if (classify(p.ipa) == SoundClass::vowel) {
      const double top = peak(start, end);
      const auto [lo, hi] = frames_in(start, end);
      for (auto f = lo; f != hi; ++f) {
        if (levels.at(Band::all, f->seconds) < top - kSoundingDb) continue;
        ++r.vowel_frames;
        if (f->lip_closure >= kShut) {
          ++r.shut_on_vowel;
          line.str("");
          line << "lips shut (" << f->lip_closure << ") at " << ms(f->seconds) << " ms on the sounding vowel " << p.ipa
               << " (" << ms(start) << ".." << ms(end) << " ms)";
          r.problems.push_back(line.str());
        }
      }
    }
    if (!bilabial_at(ph, i)) continue;
    ++r.bilabials;
    const auto closure_end_of = [&](const PhonemeSegment& q) { return q.closure > 0 ? sec(q.release()) : sec(q.end()); };
    const double closure_end = closure_end_of(p);
    // Bilabials that follow each other ("im Bambus": m, then b's closure) are one closure of
    // the lips: a frame anywhere in it counts for each.
    double run_start = start, run_end = closure_end;
    for (std::size_t k = i; k > 0 && bilabial_at(ph, k - 1) && closure_end_of(ph[k - 1]) == sec(ph[k].start); --k)
      run_start = sec(ph[k - 1].start);
    for (std::size_t k = i; k + 1 < ph.size() && bilabial_at(ph, k + 1) && closure_end_of(ph[k]) == sec(ph[k + 1].start); ++k)
      run_end = closure_end_of(ph[k + 1]);
    const auto [lo, hi] = frames_in(run_start, run_end);
    const auto first_shut = std::find_if(lo, hi, [](const PoseFrame& f) { return f.lip_closure >= kFullyShut; });
    if (first_shut == hi) {
      ++r.never_shut;
      line.str("");
      line << p.ipa << " at " << ms(start) << ".." << ms(closure_end) << " ms never shuts the lips";
      r.problems.push_back(line.str());
      continue;
    }
    // A p or b after a vowel: fully shut only once the vowel's sound has died away.
    if (i > 0 && !p.ipa.starts_with("m") && classify(ph[i - 1].ipa) == SoundClass::vowel) {
      const double top = peak(sec(ph[i - 1].start), sec(ph[i - 1].end()));
      if (levels.at(Band::all, first_shut->seconds) >= top - kSoundingDb) {
        ++r.shut_before_silence;
        line.str("");
        line << p.ipa << " fully shut at " << ms(first_shut->seconds) << " ms while the " << ph[i - 1].ipa
             << " before it still sounds";
        r.problems.push_back(line.str());
      }
    }
  }
  return r;
}

}  // namespace avspeech::acoustic
