#pragma once
// Arithmetic on times and durations that come from outside: a protocol field, a JSON line,
// an MQTT payload or a server's anchor may hold any 64-bit count, INT64_MIN and INT64_MAX
// included. A plain `a - b` on such values can overflow, which is undefined behaviour (and
// in practice a time centuries off, or a crash further on). These saturate at the ends of
// the range instead: a time too far in the past stays "very long ago", one too far ahead
// "very far ahead", so every comparison that follows still says the right thing.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

namespace avspeech {

constexpr std::int64_t saturating_add(std::int64_t a, std::int64_t b) {
  std::int64_t sum = 0;
  if (!__builtin_add_overflow(a, b, &sum)) return sum;
  return b > 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
}

constexpr std::int64_t saturating_sub(std::int64_t a, std::int64_t b) {
  std::int64_t difference = 0;
  if (!__builtin_sub_overflow(a, b, &difference)) return difference;
  return b < 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
}

constexpr std::int64_t saturating_mul(std::int64_t a, std::int64_t b) {
  std::int64_t product = 0;
  if (!__builtin_mul_overflow(a, b, &product)) return product;
  return (a < 0) == (b < 0) ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
}

template <typename Rep, typename Period>
constexpr std::chrono::duration<Rep, Period> saturating_add(std::chrono::duration<Rep, Period> a,
                                                            std::chrono::duration<Rep, Period> b) {
  return std::chrono::duration<Rep, Period>{saturating_add(a.count(), b.count())};
}

template <typename Rep, typename Period>
constexpr std::chrono::duration<Rep, Period> saturating_sub(std::chrono::duration<Rep, Period> a,
                                                            std::chrono::duration<Rep, Period> b) {
  return std::chrono::duration<Rep, Period>{saturating_sub(a.count(), b.count())};
}

// `later - earlier`, whatever the two are.
template <typename Clock, typename Duration>
constexpr Duration saturating_sub(std::chrono::time_point<Clock, Duration> later,
                                  std::chrono::time_point<Clock, Duration> earlier) {
  return saturating_sub(later.time_since_epoch(), earlier.time_since_epoch());
}

// `t + d`, whatever the two are.
template <typename Clock, typename Duration>
constexpr std::chrono::time_point<Clock, Duration> saturating_add(std::chrono::time_point<Clock, Duration> t,
                                                                  Duration d) {
  return std::chrono::time_point<Clock, Duration>{saturating_add(t.time_since_epoch(), d)};
}

// `t - d`, whatever the two are.
template <typename Clock, typename Duration>
constexpr std::chrono::time_point<Clock, Duration> saturating_sub(std::chrono::time_point<Clock, Duration> t,
                                                                  Duration d) {
  return std::chrono::time_point<Clock, Duration>{saturating_sub(t.time_since_epoch(), d)};
}

// A double (a position or an offset computed from the server's numbers) as the nearest
// int64, saturated; NaN is 0. A plain cast of a double beyond the range is undefined.
inline std::int64_t saturating_round(double x) {
  if (x != x) return 0;
  if (x <= -9.2e18) return std::numeric_limits<std::int64_t>::min();
  if (x >= 9.2e18) return std::numeric_limits<std::int64_t>::max();
  return std::llround(x);
}

// A whole number of seconds and nanoseconds (a protobuf Timestamp or Duration) as
// nanoseconds: saturated beyond about 292 years either side of the epoch (2262-04-11 is
// the last instant a signed 64-bit nanosecond count holds).
constexpr std::chrono::nanoseconds saturating_nanoseconds(std::int64_t seconds, std::int64_t nanos) {
  return std::chrono::nanoseconds{saturating_add(saturating_mul(seconds, 1'000'000'000), nanos)};
}

}  // namespace avspeech
