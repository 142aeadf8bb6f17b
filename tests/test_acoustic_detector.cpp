// The acoustic check's own detector (bench/acoustic/), validated on synthetic signals whose
// boundaries are known exactly: a vowel-like harmonic sound, a stop's silent closure, a
// noise burst, a low-passed murmur, a vowel fading in over 40 ms. Nothing of eSpeak NG.
// ctest-labels: unit
// ctest-link: avspeech_acoustic
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "bench/acoustic/acoustic_check.hpp"
#include "bench/acoustic/level_change.hpp"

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
