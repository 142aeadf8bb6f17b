#pragma once
// Random numbers without state: a well-mixed hash of a seed and of what they are for (an
// utterance, a phoneme, a time slot), so that every display draws the same ones.
#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace avspeech::life {

// What a number is drawn for (the first key), so that no two uses share their numbers.
enum Key : std::uint64_t {
  kYawKey = 1,
  kPitchKey,
  kRollKey,
  kBlinkKey,
  kFixationKey,
  kFixationTimeKey,
  kAversionKey,
};

// splitmix64's finalizer.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// A number in [0, 1) for the seed and the keys.
inline double uniform(std::uint64_t seed, std::initializer_list<std::uint64_t> keys) {
  std::uint64_t h = mix(seed);
  for (const std::uint64_t k : keys) h = mix(h ^ k);
  return static_cast<double>(h >> 11) / 0x1p53;
}

// ... in [-1, 1).
inline double signed_uniform(std::uint64_t seed, std::initializer_list<std::uint64_t> keys) {
  return 2 * uniform(seed, keys) - 1;
}

// A hump of height 1 over [0, 1], smooth at both ends.
inline double hump(double u) {
  if (u <= 0 || u >= 1) return 0;
  const double s = std::sin(3.141592653589793 * u);
  return s * s;
}

inline double smoothstep(double x) {
  x = x < 0 ? 0 : x > 1 ? 1 : x;
  return x * x * (3 - 2 * x);
}

// A smooth wandering signal of time with a standard deviation of 1: three sines of
// incommensurate periods from `period` down, their phases drawn from the seed and `axis`.
inline double drift(std::uint64_t seed, std::uint64_t axis, double t, double period) {
  constexpr double kTwoPi = 6.283185307179586;
  constexpr double kRatios[] = {1.0, 0.618034, 0.381966};
  double sum = 0;
  for (std::uint64_t i = 0; i < 3; ++i)
    sum += std::sin(kTwoPi * (t / (period * kRatios[i]) + uniform(seed, {axis, i})));
  return sum * 0.816497;  // each sine's variance is 1/2: three of them, sqrt(2/3)
}

}  // namespace avspeech::life
