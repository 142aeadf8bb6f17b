#pragma once
// Time as value types. Server time is the server's steady clock in integer nanoseconds; a
// client's own steady clock is local time, a type of its own (the two differ by an offset
// that only the clock estimate knows: another machine, another time namespace); audio
// positions are integer sample indices at an utterance's sample rate.
#include <chrono>
#include <cstdint>

namespace avspeech {

using ServerClock = std::chrono::steady_clock;
using Nanoseconds = std::chrono::nanoseconds;
using ServerTime = std::chrono::time_point<ServerClock, Nanoseconds>;

// A sample index (or a count of samples) within one utterance.
using SampleIndex = std::int64_t;

// Utterances are numbered by the server from 1; 0 means "no utterance".
using UtteranceId = std::uint64_t;

inline ServerTime server_now() { return std::chrono::time_point_cast<Nanoseconds>(ServerClock::now()); }

inline std::int64_t to_ns(ServerTime t) { return t.time_since_epoch().count(); }
inline ServerTime from_ns(std::int64_t ns) { return ServerTime{Nanoseconds{ns}}; }

// A client's steady clock: it reads the same steady clock as the server's does, but its
// readings are not server time, so it is a clock of its own and its time points do not mix
// with ServerTime (ClockEstimator maps one onto the other).
struct LocalClock {
  using rep = Nanoseconds::rep;
  using period = Nanoseconds::period;
  using duration = Nanoseconds;
  using time_point = std::chrono::time_point<LocalClock, Nanoseconds>;
  static constexpr bool is_steady = true;
  static time_point now() noexcept {
    return time_point(std::chrono::duration_cast<Nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()));
  }
};
using LocalTime = LocalClock::time_point;

inline LocalTime local_now() { return LocalClock::now(); }
inline std::int64_t to_ns(LocalTime t) { return t.time_since_epoch().count(); }
inline LocalTime local_from_ns(std::int64_t ns) { return LocalTime{Nanoseconds{ns}}; }

// Conversions between samples and durations round to nearest, in integer arithmetic.
constexpr Nanoseconds samples_to_duration(SampleIndex samples, int sample_rate) {
  const std::int64_t half = sample_rate / 2;
  return Nanoseconds{(samples * 1'000'000'000 + (samples >= 0 ? half : -half)) / sample_rate};
}

constexpr SampleIndex duration_to_samples(Nanoseconds d, int sample_rate) {
  const std::int64_t scaled = d.count() * sample_rate;
  return (scaled + (scaled >= 0 ? 500'000'000 : -500'000'000)) / 1'000'000'000;
}

constexpr double samples_to_ms(SampleIndex samples, int sample_rate) {
  return static_cast<double>(samples) * 1000.0 / sample_rate;
}

constexpr SampleIndex ms_to_samples(double ms, int sample_rate) {
  return static_cast<SampleIndex>(ms * sample_rate / 1000.0 + (ms >= 0 ? 0.5 : -0.5));
}

}  // namespace avspeech
