#include "bench/acoustic/acoustic_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bench/acoustic/level_change.hpp"

namespace avspeech::acoustic {
namespace {

bool starts_with_any(std::string_view ipa, std::initializer_list<std::string_view> symbols) {
  return std::any_of(symbols.begin(), symbols.end(), [&](std::string_view s) { return ipa.starts_with(s); });
}

constexpr double kShut = 0.8;       // lip_closure from which the lips count as shut
constexpr double kFullyShut = 0.95;
constexpr double kSoundingDb = 15;  // a vowel sounds while within this of its peak
constexpr double kMinChangeDb = 6;  // a landmark is a level change of at least this

double ms(double seconds) { return seconds * 1000; }

bool bilabial_at(const std::vector<PhonemeSegment>& ph, std::size_t i) {
  const std::string& ipa = ph[i].ipa;
  return ipa.starts_with("p") || ipa.starts_with("b") || ipa.starts_with("m");
}

}  // namespace

SoundClass classify(std::string_view ipa) {
  if (ipa.empty()) return SoundClass::pause;
  if (starts_with_any(ipa, {"a", "e", "i", "o", "u", "y", "æ", "ɑ", "ɒ", "ɐ", "ʌ", "ɔ", "ə", "ɚ", "ɛ", "ɜ", "ɝ", "ɪ",
                            "ɨ", "ʊ", "ʉ", "ɯ", "ø", "œ", "ɵ", "ɤ", "ᵻ", "ɘ", "ɞ", "ɶ", "ä"}))
    return SoundClass::vowel;
  if (starts_with_any(ipa, {"p", "b", "t", "d", "k", "ɡ", "g", "c", "ɟ", "q", "ʈ", "ɖ", "ʔ"})) return SoundClass::stop;
  if (starts_with_any(ipa, {"m", "n", "ŋ", "ɲ", "ɳ", "ɴ", "ɱ"})) return SoundClass::nasal;
  if (starts_with_any(ipa, {"l", "ɫ", "ɭ", "ʎ", "r", "ɾ", "ɹ", "ʁ", "ʀ", "ɻ", "w", "j", "ɥ", "ɰ", "ʋ"}))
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

std::vector<BoundaryOffset> measure_boundaries(const BandLevels& levels, const UtteranceTimeline& timeline) {
  const auto& ph = timeline.phonemes();
  const double rate = timeline.sample_rate();
  const auto sec = [&](SampleIndex s) { return static_cast<double>(s) / rate; };
  std::vector<BoundaryOffset> out;
  constexpr double kReach = 0.040;
  for (std::size_t i = 1; i < ph.size(); ++i) {
    const PhonemeSegment& prev = ph[i - 1];
    const PhonemeSegment& cur = ph[i];
    if (prev.end() != cur.start) continue;  // a gap: no boundary between the two
    const SoundClass a = classify(prev.ipa), b = classify(cur.ipa);
    const double boundary = sec(cur.start);
    // Search between the middles of the two sounds, at most kReach from the boundary.
    // (After a stop, from its release: the burst is a change of its own.)
    const double prev_middle = prev.closure > 0 ? sec(prev.release()) + 0.002 : sec(prev.start) + sec(prev.duration) / 2;
    const double from = std::max(prev_middle, boundary - kReach);
    const double to = std::min(sec(cur.closure > 0 ? cur.release() : cur.start + cur.duration / 2), boundary + kReach);
    const auto measure = [&](const char* what, Band band, Change change, double t, double lo, double hi) {
      const auto found = find_change(levels, band, change, lo, hi, kMinChangeDb);
      out.push_back({what, cur.ipa, t, found ? std::optional<double>(found->landmark) : std::nullopt});
    };
    const bool sounding_before = a != SoundClass::pause;
    switch (b) {
      case SoundClass::stop:
        if (sounding_before) measure("stop closure", Band::all, Change::fall, boundary, from, to);
        if (cur.closure > 0 && cur.closure < cur.duration) {
          const double release = sec(cur.release());
          measure("stop release", Band::high, Change::rise, release, std::max(boundary, release - kReach),
                  std::min(sec(cur.end()), release + kReach));
        }
        break;
      case SoundClass::nasal:
        if (a == SoundClass::vowel) measure("nasal", Band::mid, Change::fall, boundary, from, to);
        break;
      case SoundClass::liquid:
        if (a == SoundClass::vowel) measure("liquid/glide", Band::mid, Change::fall, boundary, from, to);
        break;
      case SoundClass::fricative:
        if (a == SoundClass::vowel || a == SoundClass::pause || a == SoundClass::stop)
          measure("fricative", Band::high, Change::rise, boundary, from, to);
        break;
      case SoundClass::vowel:
        // After a release or frication, the whole level rises with the voice (the formants'
        // band alone already rises through an aspiration); after a sonorant, the formants'.
        if (a == SoundClass::stop) measure("vowel after stop", Band::all, Change::rise, boundary, from, to);
        else if (a == SoundClass::nasal) measure("vowel after nasal", Band::mid, Change::rise, boundary, from, to);
        else if (a == SoundClass::liquid) measure("vowel after liquid/glide", Band::mid, Change::rise, boundary, from, to);
        else if (a == SoundClass::fricative) measure("vowel after fricative", Band::all, Change::rise, boundary, from, to);
        break;
      case SoundClass::pause:
        if (sounding_before && cur.duration > 0)
          measure("pause", Band::all, Change::fall, boundary, from, std::min(sec(cur.end()), boundary + kReach));
        break;
      case SoundClass::other: break;
    }
  }
  return out;
}

std::vector<PoseFrame> read_poses(const std::string& path) {
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header)) throw std::runtime_error(path + ": empty");
  std::vector<std::string> names;
  {
    std::istringstream h(header.substr(header.find_first_not_of("# ")));
    for (std::string name; std::getline(h, name, '\t');) names.push_back(name);
  }
  const auto column = std::find(names.begin(), names.end(), "lip_closure");
  if (column == names.end()) throw std::runtime_error(path + ": no lip_closure column");
  const auto index = static_cast<std::size_t>(column - names.begin());
  std::vector<PoseFrame> frames;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::istringstream l(line);
    for (std::string f; std::getline(l, f, '\t');) fields.push_back(f);
    if (fields.size() <= index) continue;
    frames.push_back({std::stod(fields[0]), std::stod(fields[index])});
  }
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
