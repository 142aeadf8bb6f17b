// The acoustic check's own detector (bench/acoustic/), validated on synthetic signals whose
// boundaries are known exactly: a vowel-like harmonic sound, a stop's silent closure, a
// noise burst, a low-passed murmur, a vowel fading in over 40 ms. Nothing of eSpeak NG.
// ctest-labels: unit
// ctest-link: avspeech_acoustic
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <optional>
#include <random>

#include "bench/acoustic/acoustic_check.hpp"
#include "bench/acoustic/level_change.hpp"
#include "bench/acoustic/spectral_shape.hpp"
#include "bench/acoustic/spectral_transition.hpp"

using namespace avspeech;
using namespace avspeech::acoustic;

namespace {

constexpr int kRate = 22050;

// Harmonics of 120 Hz: all of them up to 4 kHz ("vowel"), or only those under 400 Hz ("murmur").
double harmonic(double t, double top_hz) {
  double v = 0;
  for (int h = 1; h * 120.0 < top_hz; ++h) v += std::sin(2 * std::numbers::pi * 120.0 * h * t) / std::sqrt(h);
  return v;
}

struct Synth {
  Recording r{kRate, {}};
  std::mt19937 random{3};
  std::normal_distribution<double> noise{0, 1};
  double previous_noise = 0;
  void add(double seconds, const auto& sample) {
    const auto n = static_cast<std::size_t>(std::lround(seconds * kRate));
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(r.samples.size()) / kRate;
      r.samples.push_back(static_cast<std::int16_t>(std::clamp(sample(t, static_cast<double>(i) / static_cast<double>(n)), -32000.0, 32000.0)));
    }
  }
  double hiss() {  // white noise, differenced: most of its energy above 3.5 kHz
    const double x = noise(random);
    const double y = x - previous_noise;
    previous_noise = x;
    return y;
  }
};

}  // namespace

TEST_CASE("the detector finds the level changes of synthetic sounds within 3 ms of where they are (a fade: 6)") {
  Synth s;
  s.add(0.200, [](double t, double) { return 2500 * harmonic(t, 4000); });           // vowel 0..200 ms
  s.add(0.040, [](double, double) { return 0.0; });                                   // closure 200..240
  s.add(0.030, [&](double, double) { return 600 * s.hiss(); });                       // burst 240..270
  s.add(0.200, [](double t, double) { return 2500 * harmonic(t, 4000); });           // vowel 270..470
  s.add(0.080, [](double t, double) { return 1200 * harmonic(t, 400); });            // murmur 470..550
  s.add(0.200, [](double t, double u) {                                               // vowel fading in 550..590
    const double fade = std::min(1.0, u * 0.200 / 0.040);
    return 1200 * harmonic(t, 400) * (1 - fade) + 2500 * harmonic(t, 4000) * fade;
  });
  s.add(0.100, [](double, double) { return 0.0; });
  const BandLevels levels(s.r);
  const auto near = [&](Band b, Change c, double at_ms, double from_ms = -1, double within_ms = 3) {
    const double from = from_ms >= 0 ? from_ms / 1000 : at_ms / 1000 - 0.040;
    const auto found = find_change(levels, b, c, from, at_ms / 1000 + 0.040, 6);
    REQUIRE(found);
    INFO("expected at " << at_ms << " ms, found at " << found->landmark * 1000 << " ms (ramp "
                        << found->ramp_start * 1000 << ".." << found->ramp_end * 1000 << ")");
    CHECK(std::abs(found->landmark * 1000 - at_ms) <= within_ms);
  };
  near(Band::all, Change::fall, 200);   // where the sound stops: a closure starts
  near(Band::high, Change::rise, 240);  // the burst
  near(Band::all, Change::rise, 270, 242);  // the vowel after it (searched from after the burst's onset)
  near(Band::mid, Change::fall, 470);   // vowel into murmur: a nasal starts
  // Murmur into a vowel fading in: the start of the transition. A fade shows in dB only once
  // it has grown: the detector finds its start up to ~6 ms late (a bias the report states).
  near(Band::mid, Change::rise, 550, -1, 6);
  // Where nothing changes by 6 dB there is no landmark, and a rise is no fall.
  CHECK_FALSE(find_change(levels, Band::all, Change::fall, 0.050, 0.150, 6));
  CHECK_FALSE(find_change(levels, Band::high, Change::fall, 0.230, 0.252, 6));
}

TEST_CASE("the detector's classes of sound come from the IPA") {
  CHECK(classify("") == SoundClass::pause);
  CHECK(classify("ɑː") == SoundClass::vowel);
  CHECK(classify("əl") == SoundClass::vowel);
  CHECK(classify("tʃ") == SoundClass::stop);
  CHECK(classify("b") == SoundClass::stop);
  CHECK(classify("mʲ") == SoundClass::nasal);
  CHECK(classify("ɹ") == SoundClass::liquid);
  CHECK(classify("j") == SoundClass::liquid);
  CHECK(classify("ð") == SoundClass::fricative);
  CHECK(classify("ʁ") == SoundClass::liquid);
  // Laterals, taps and trills touch: measured by their level, not their formants.
  CHECK(classify("l") == SoundClass::lateral);
  CHECK(classify("ɭ") == SoundClass::lateral);
  CHECK(classify("ɾ") == SoundClass::lateral);
  CHECK(classify("r") == SoundClass::lateral);
}

TEST_CASE("a vowel after a voiceless fricative as loud as its onset is found where its formants appear") {
  // es "s e": 200 ms of hiss, then a vowel as loud overall, which swells by 10 dB only from
  // 20 ms into it. The whole level first rises over 15 ms late; the formants' level (7 dB:
  // the hiss has little energy at 800-3500 Hz) at once.
  Synth s;
  s.add(0.200, [&](double, double) { return 1000 * s.hiss(); });
  s.add(0.020, [](double t, double) { return 1000 * harmonic(t, 4000); });
  s.add(0.200, [](double t, double u) { return 1000 * harmonic(t, 4000) * (1 + 2 * std::min(1.0, u * 5)); });
  const BandLevels levels(s.r);
  const SpectralShape shape(s.r);
  UtteranceTimeline t(1, kRate);
  TimelineChunk c;
  c.phonemes = {{"s", 0, 4410}, {"e", 4410, 4851}};
  c.visemes = {{Viseme::SS, 0, 4410, 0}, {Viseme::E, 4410, 4851, 1}};
  c.end = 9261;
  c.final = true;
  t.append(c);
  const auto whole = find_change(levels, Band::all, Change::rise, 0.160, 0.280, 6);
  REQUIRE(whole);
  CHECK(whole->landmark > 0.215);
  const auto offsets = measure_boundaries(levels, shape, t);
  const auto vowel = std::find_if(offsets.begin(), offsets.end(),
                                  [](const BoundaryOffset& b) { return b.measured == "vowel after fricative"; });
  REQUIRE(vowel != offsets.end());
  REQUIRE(vowel->landmark);
  INFO("the vowel's formants appear at 200 ms, found at " << *vowel->landmark * 1000 << " ms; the whole level rises at "
                                                          << whole->landmark * 1000);
  // Within 8 ms: one ramp fitted over the step and the swell after it starts a little late.
  CHECK(std::abs(*vowel->landmark - 0.200) <= 0.008);
}

TEST_CASE("the lips check counts shut lips on a sounding vowel and bilabials that never shut") {
  // 200 ms vowel, 40 ms p closure (silence), 200 ms vowel.
  Synth s;
  s.add(0.200, [](double t, double) { return 2500 * harmonic(t, 4000); });
  s.add(0.040, [](double, double) { return 0.0; });
  s.add(0.200, [](double t, double) { return 2500 * harmonic(t, 4000); });
  const BandLevels levels(s.r);
  UtteranceTimeline t(1, kRate);
  TimelineChunk c;
  c.phonemes = {{"a", 0, 4410}, {"p", 4410, 882, 882}, {"a", 5292, 4410}};
  c.visemes = {{Viseme::aa, 0, 4410, 0}, {Viseme::PP, 4410, 882, 1}, {Viseme::aa, 5292, 4410, 2}};
  c.end = 9702;
  c.final = true;
  t.append(c);
  std::vector<PoseFrame> good, late, never;
  for (double f = 0; f < 0.44; f += 0.005) {
    good.push_back({f, f > 0.205 && f < 0.235 ? 1.0 : 0.0});
    late.push_back({f, f > 0.205 && f < 0.260 ? 1.0 : 0.0});   // still shut 20 ms into the vowel
    never.push_back({f, f > 0.205 && f < 0.235 ? 0.7 : 0.0});  // never fully shut
  }
  const LipReport g = check_lips(levels, t, good);
  CHECK(g.shut_on_vowel == 0);
  CHECK(g.bilabials == 1);
  CHECK(g.never_shut == 0);
  CHECK(g.vowel_frames > 70);
  CHECK(check_lips(levels, t, late).shut_on_vowel >= 3);
  CHECK(check_lips(levels, t, never).never_shut == 1);
}

namespace {

// A formant synthesizer: a 120 Hz pulse train (its pitch falling slowly, as speech's does)
// through four cascaded resonators whose frequencies hold, then move linearly from
// `from` to `to` over `ramp_s` starting at `onset_s`, then hold: a liquid or glide and the
// vowel after it, with a transition whose onset is known exactly.
struct Formants {
  double f1, f2, f3, f4;
};
Recording formant_transition(Formants from, Formants to, double onset_s, double ramp_s, double total_s) {
  Recording r{kRate, {}};
  const auto n = static_cast<std::size_t>(total_s * kRate);
  constexpr std::array<double, 4> bandwidth = {80, 100, 150, 200};
  std::array<double, 4> y1{}, y2{};
  double phase = 0, source = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kRate;
    const double u = std::clamp((t - onset_s) / std::max(ramp_s, 1e-9), 0.0, 1.0);
    const std::array<double, 4> f = {from.f1 + (to.f1 - from.f1) * u, from.f2 + (to.f2 - from.f2) * u,
                                     from.f3 + (to.f3 - from.f3) * u, from.f4 + (to.f4 - from.f4) * u};
    const double f0 = 125 - 20 * t / total_s;
    phase += f0 / kRate;
    double x = 0;
    if (phase >= 1) {
      phase -= 1;
      x = 1;
    }
    source = 0.97 * source + x;  // a glottal pulse's falling spectrum
    double v = source;
    for (std::size_t k = 0; k < 4; ++k) {
      const double rr = std::exp(-std::numbers::pi * bandwidth[k] / kRate);
      const double b = 2 * rr * std::cos(2 * std::numbers::pi * f[k] / kRate), c = -rr * rr;
      const double out = (1 - b - c) * v + b * y1[k] + c * y2[k];
      y2[k] = y1[k];
      y1[k] = out;
      v = out;
    }
    r.samples.push_back(static_cast<std::int16_t>(std::clamp(3000 * v, -32000.0, 32000.0)));
  }
  return r;
}

// One synthetic transition: its name, the formants it moves between, and how long it takes.
struct Case {
  const char* name;
  Formants from, to;
  double ramp_s;
};

}  // namespace

TEST_CASE("the spectral shape finds where a formant transition starts, where the level hardly changes") {
  // Formant targets after Peterson & Barney and Espy-Wilson's liquids (Hz).
  const Case cases[] = {
      {"l -> a", {360, 1000, 2700, 3500}, {750, 1250, 2600, 3600}, 0.040},
      {"r -> e", {400, 1100, 1600, 3300}, {580, 1800, 2600, 3500}, 0.050},
      {"w -> i", {320, 700, 2300, 3300}, {280, 2250, 2950, 3600}, 0.070},
      {"j -> u", {270, 2200, 3000, 3700}, {320, 900, 2300, 3400}, 0.060},
      {"l -> i, abrupt (a lateral release)", {360, 1000, 2700, 3500}, {280, 2250, 2950, 3600}, 0.0},
  };
  std::vector<double> mid_band_change;
  constexpr double kOnset = 0.200;
  for (const Case& c : cases) {
    const Recording r = formant_transition(c.from, c.to, kOnset, c.ramp_s, 0.450);
    const SpectralShape shape(r);
    const BandLevels levels(r);
    // The check's window for a vowel after a liquid (25 ms before the claimed boundary, 60
    // after), the claim 20 ms early to 10 ms late: the onset found does not move with it.
    for (const double claim : {kOnset - 0.020, kOnset - 0.010, kOnset, kOnset + 0.010, kOnset + 0.020}) {
      const auto found = find_transition(shape, claim - 0.025, claim + 0.035, 3);
      REQUIRE(found);
      INFO(c.name << ": onset at " << kOnset * 1000 << " ms, claim " << claim * 1000 << ", found "
                  << found->onset * 1000 << " .. " << found->end * 1000 << " ms, " << found->change_db << " dB");
      CHECK(found->change_db >= 3);
      if (claim > kOnset + 0.015) {
        // Only 5 ms of the window lie before the onset, less than the 20 ms analysis
        // window's smear: the onset is found late, but the claim still shows 7 ms late or more.
        CHECK(claim - found->onset >= 0.007);
      } else if (c.ramp_s > 0) {
        // A glide: within 5 ms with at least 25 ms of the window before its onset, within 9
        // with 15 ms (a glide that starts slowly in the shape is found a little late).
        CHECK(std::abs(found->onset - kOnset) <= (claim > kOnset ? 0.009 : 0.005));
      } else {
        // A step (no glide) is found up to 10 ms early: the smear, which a glide does not show.
        CHECK((found->onset <= kOnset + 0.002 && found->onset >= kOnset - 0.010));
      }
    }
    // What the level alone sees of the same change (the formants' band, 30 ms either side).
    mid_band_change.push_back(
        std::abs(levels.at(Band::mid, kOnset + c.ramp_s + 0.030) - levels.at(Band::mid, kOnset - 0.030)));
  }
  // w -> i changes the formants' band level by about as little as the level detector's
  // threshold (6 dB): the shape sees it at 14 dB.
  CHECK(*std::min_element(mid_band_change.begin(), mid_band_change.end()) < 6.5);
  // A steady vowel whose pitch falls has no transition of 3 dB.
  const Recording steady = formant_transition({700, 1200, 2600, 3500}, {700, 1200, 2600, 3500}, kOnset, 0.040, 0.450);
  CHECK_FALSE(find_transition(SpectralShape(steady), 0.100, 0.300, 3));
}

TEST_CASE("a weak fricative after a bright vowel: its high band does not rise, its share of the level does") {
  Synth s;
  // A vowel with harmonics up to 8 kHz (a front vowel's upper formants), then, after a 12 ms
  // gap of silence (as eSpeak NG leaves before many fricatives), frication weaker above
  // 3.5 kHz than the vowel was, but now most of the level.
  s.add(0.200, [](double t, double) {
    double v = 0;  // harmonics of 120 Hz up to 8 kHz, falling 6 dB per octave
    for (int h = 1; h * 120.0 < 8000; ++h) v += std::sin(2 * std::numbers::pi * 120.0 * h * t) / h;
    return 2500 * v;
  });
  s.add(0.012, [](double, double) { return 0.0; });
  s.add(0.150, [&](double, double) { return 150 * s.hiss(); });
  const BandLevels levels(s.r);
  INFO("high band: vowel " << levels.at(Band::high, 0.150) << " dB, fricative " << levels.at(Band::high, 0.280) << " dB");
  REQUIRE(levels.at(Band::high, 0.280) < levels.at(Band::high, 0.150));
  CHECK_FALSE(find_change(levels, Band::high, Change::rise, 0.212 - 0.040, 0.212 + 0.020, 6));
  const auto share = find_change(levels, Band::high_share, Change::rise, 0.212 - 0.040, 0.212 + 0.020, 6);
  REQUIRE(share);
  INFO("the share rises at " << share->landmark * 1000 << " ms (frication from 212)");
  // Frames whose window reaches into the gap are left out: found up to 4 ms late.
  CHECK(std::abs(share->landmark - 0.212) <= 0.004);
}

TEST_CASE("the spectral shape finds where a transition into a liquid or glide arrives") {
  const Case cases[] = {
      {"a -> l", {750, 1250, 2600, 3600}, {360, 1000, 2700, 3500}, 0.030},
      {"e -> r", {580, 1800, 2600, 3500}, {400, 1100, 1600, 3300}, 0.040},
      {"i -> w", {280, 2250, 2950, 3600}, {320, 700, 2300, 3300}, 0.040},
      {"u -> j", {320, 900, 2300, 3400}, {270, 2200, 3000, 3700}, 0.030},
  };
  for (const Case& c : cases) {
    const double arrival = 0.200 + c.ramp_s;
    const Recording r = formant_transition(c.from, c.to, 0.200, c.ramp_s, 0.450);
    const SpectralShape shape(r);
    // The check's window for a liquid after a vowel: 40 ms before its boundary, 25 after.
    for (const double claim : {arrival - 0.010, arrival, arrival + 0.010}) {
      const auto found = find_transition(shape, claim - 0.040, claim + 0.025, 3);
      REQUIRE(found);
      INFO(c.name << ": arrives at " << arrival * 1000 << " ms, claim " << claim * 1000 << ", found "
                  << found->onset * 1000 << " .. " << found->end * 1000 << " ms");
      // Transitions of 30-40 ms arrive within 6 ms. (A long glide's shape saturates before
      // its formants arrive: 60-70 ms glides are found to end up to ~20 ms early, which is
      // why a vowel's onset, not its arrival, is what the check measures after a liquid.)
      CHECK(std::abs(found->end - arrival) <= 0.006);
    }
  }
}

namespace {

// A voice made as eSpeak NG makes one: a glottal pulse every `period`, each ringing through
// damped formants (a close vowel: F1 280, F2 1900, F3 2500 Hz, bandwidths 60-150 Hz, so that
// the 800-3500 Hz band's energy comes in a burst after each pulse). From `murmur_at` on, the
// formants above 800 Hz are `fall_db` weaker (a nasal's murmur); F1 and the pitch stay.
// A voice whose formants above 800 Hz are `mid_db(pulse time)` dB weaker at each pulse.
Recording pulsed_voice(double period, double seconds, const std::function<double(double)>& mid_db) {
  struct Formant {
    double hz, bandwidth, amplitude;
    bool mid;
  };
  const Formant formants[] = {{280, 60, 1.0, false}, {1900, 120, 0.8, true}, {2500, 150, 0.5, true}};
  Recording r{kRate, std::vector<std::int16_t>(static_cast<std::size_t>(seconds * kRate))};
  for (double pulse = 0.020; pulse < seconds - 0.020; pulse += period) {
    const double mid = std::pow(10.0, -mid_db(pulse) / 20);
    for (std::size_t i = static_cast<std::size_t>(std::ceil(pulse * kRate)); i < r.samples.size(); ++i) {
      const double t = static_cast<double>(i) / kRate, age = t - pulse;
      if (age > 0.030) break;
      double v = 0;
      for (const Formant& f : formants) {
        const double gain = f.mid ? mid : 1.0;
        v += gain * f.amplitude * std::exp(-std::numbers::pi * f.bandwidth * age) * std::sin(2 * std::numbers::pi * f.hz * age);
      }
      r.samples[i] = static_cast<std::int16_t>(std::clamp(r.samples[i] + 6000 * v, -32000.0, 32000.0));
    }
  }
  return r;
}
Recording pulsed_voice(double period, double murmur_at, double fall_db, double seconds) {
  return pulsed_voice(period, seconds, [=](double pulse) { return pulse >= murmur_at ? fall_db : 0.0; });
}

}  // namespace

TEST_CASE("a level landmark between two voiced sounds is read per glottal period, not off the pulses' ripple") {
  // fr "y m" at 96 Hz: the formants' level in a 10 ms window swings by ~14 dB with each
  // pulse, more than it falls into the murmur; a fit of the check's minimum fall (6 dB) found
  // a swing of the ripple 37 ms early. Per period the fall is smaller than the minimum.
  constexpr double kMurmurAt = 0.3001;  // the first weaker pulse is the first at or after it
  for (const double period : {1 / 95.0, 1 / 110.0, 1 / 140.0}) {
    double first_weak = 0.020;
    while (first_weak < kMurmurAt) first_weak += period;
    // A change from one pulse to the next is no finer than the gap between them: the fall
    // ends after the last full pulse has rung out (3 ms: F2's bandwidth) and by the first
    // weak one.
    const auto between_pulses = [&](const std::optional<LevelChange>& found, double claim) {
      REQUIRE(found);
      INFO("period " << period * 1000 << " ms: the murmur starts with the pulse at " << first_weak * 1000 << " ms, claim "
                     << claim * 1000 << ", found " << found->landmark * 1000 << " ms");
      CHECK(found->landmark >= first_weak - period + 0.003);
      CHECK(found->landmark <= first_weak + 0.001);
    };
    // The check's window for a nasal after a vowel: 40 ms either side of the boundary, the
    // boundary claimed anywhere within 10 ms of the change.
    const auto window = [](double claim) { return std::pair{claim - 0.040, claim + 0.040}; };
    {
      const BandLevels levels(pulsed_voice(period, kMurmurAt, 8, 0.600));
      double lowest = 1e9, highest = -1e9;
      for (std::size_t k = 150; k < 250; ++k) {
        lowest = std::min(lowest, levels.level(Band::mid, k));
        highest = std::max(highest, levels.level(Band::mid, k));
      }
      INFO("period " << period * 1000 << " ms: the 10 ms level swings " << highest - lowest << " dB in the vowel; period read "
                     << levels.glottal_period(200) * 1000 << " ms");
      CHECK(std::abs(levels.glottal_period(200) - period) < 0.0002);
      // A fall larger than the minimum: found between the pulses.
      for (const double claim : {first_weak - 0.010, first_weak, first_weak + 0.010}) {
        const auto [from, to] = window(claim);
        between_pulses(find_change(levels, Band::mid, Change::fall, from, to, 6, Level::per_period), claim);
      }
    }
    // A fall of 4 dB: no fall of 6 is there, whatever the window's phase against the pulses
    // (the 10 ms level reads one off the ripple, 24-46 ms from the change, for some of these
    // windows); with a minimum of 3 dB, it is found between the pulses.
    const BandLevels levels(pulsed_voice(period, kMurmurAt, 4, 0.600));
    for (int shift_ms = -10; shift_ms <= 10; shift_ms += 2) {
      const double claim = first_weak + shift_ms / 1000.0;
      const auto [from, to] = window(claim);
      const auto found = find_change(levels, Band::mid, Change::fall, from, to, 6, Level::per_period);
      INFO("period " << period * 1000 << " ms, claim " << claim * 1000 << " ms: a 6 dB fall found at "
                     << (found ? found->landmark * 1000 : 0) << " ms (the change: " << first_weak * 1000 << ")");
      CHECK_FALSE(found);
      between_pulses(find_change(levels, Band::mid, Change::fall, from, to, 3, Level::per_period), claim);
    }
  }
}

TEST_CASE("a trill is found at its first contact, not at the deepest or across the opening to the next") {
  // ru "ɨ r": the formants' level falls at the first contact, opens, falls deeper at the
  // second contact 18 ms later, opens again, and the vowel follows (dB below the vowel).
  struct Trill {
    double first, opening, second;
  };
  constexpr double kContact = 0.3001;
  for (const Trill trill : {Trill{16, 10, 28}, Trill{10, 4, 28}}) {
    const auto mid_db = [&](double pulse) {
      const double t = pulse - kContact;
      if (t < 0 || t >= 0.045) return 0.0;
      return t < 0.008 ? trill.first : t < 0.018 ? trill.opening : t < 0.028 ? trill.second : trill.opening;
    };
    for (const double period : {1 / 95.0, 1 / 110.0, 1 / 140.0}) {
      const BandLevels levels(pulsed_voice(period, 0.600, mid_db));
      double first_weak = 0.020;
      while (first_weak < kContact) first_weak += period;
      // The check's window for a lateral, tap or trill after a vowel: 40 ms before, 25 after.
      for (const double claim : {first_weak - 0.005, first_weak, first_weak + 0.005}) {
        const double from = claim - 0.040;
        const auto fall = find_change(levels, Band::mid, Change::fall, from, claim + 0.025, 6, Level::per_period);
        REQUIRE(fall);
        const double first = end_of_first_fall(levels, Band::mid, from, *fall, 6, Level::per_period);
        INFO("contacts " << trill.first << ", " << trill.second << " dB; period " << period * 1000
                         << " ms: the first contact starts with the pulse at " << first_weak * 1000 << " ms, claim "
                         << claim * 1000 << "; the fit's fall ends at " << fall->landmark * 1000 << " ms (ramp "
                         << fall->ramp_start * 1000 << ".." << fall->ramp_end * 1000 << "), the first at " << first * 1000);
        CHECK(first >= first_weak - period + 0.003);
        CHECK(first <= first_weak + 0.001);
      }
    }
  }
}
