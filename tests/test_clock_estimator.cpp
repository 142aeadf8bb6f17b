// The clock estimator against simulated links: offsets, asymmetric jitter, drift, late and
// lost replies. Deterministic (seeded), simulated time only: nothing sleeps.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <queue>
#include <random>
#include <vector>

#include "common/clock_estimator.hpp"
#include "common/clock_options.hpp"

using namespace avspeech;

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kSecond = 1'000'000'000;
constexpr double kUs = 1000.0;

using Rng = std::mt19937_64;
using Delay = std::function<double(Rng&)>;  // one-way delay, ns

Delay uniform_ms(double lo, double hi) {
  return [=](Rng& rng) { return std::uniform_real_distribution<double>(lo, hi)(rng) * kMs; };
}
// A floor plus an exponential tail.
Delay exponential_ms(double floor, double mean) {
  return [=](Rng& rng) { return (floor + std::exponential_distribution<double>(1 / mean)(rng)) * kMs; };
}

// The client's steady clock reads server_time * (1 + drift) + offset.
struct Scenario {
  const char* name = "";
  std::uint64_t seed = 1;
  double drift = 0;
  std::int64_t offset = 0;
  Delay up = uniform_ms(0.1, 0.5);
  Delay down = uniform_ms(0.1, 0.5);
  double late_fraction = 0;  // replies delayed by a further 50-500 ms
  double lost_fraction = 0;  // exchanges that never return
  std::int64_t bogus_at = -1;  // when set: one reply at this time carries a server time 50 ms off
  std::int64_t duration = 600 * kSecond;
  ClockEstimator::Options options = shipped_clock_options();
};

// Figures in ns: "burst" from 1 s on (the burst is over), "minute" from 60 s on.
struct Result {
  double error_burst = 0, bound_burst = 0, error_minute = 0, bound_minute = 0, error_overall = 0;
  double square_sum_minute = 0;
  std::size_t count_minute = 0;
  double rms_minute() const {
    return count_minute ? std::sqrt(square_sum_minute / static_cast<double>(count_minute)) : 0;
  }
  double worst_ratio = 0;      // largest |error| / bound seen
  double max_drift_error = 0;  // ppm, from 60 s on
  std::size_t violations = 0, checks = 0, non_monotonic = 0, bad_rate = 0, bad_inverse = 0, steps = 0;
  std::size_t samples = 0;
  double final_drift = 0, true_drift = 0;
};

class Simulation {
 public:
  explicit Simulation(const Scenario& s) : s_(s), rng_(s.seed) {}

  std::int64_t local_at(double server) const {
    return std::llround(server + server * s_.drift) + s_.offset;
  }
  double server_at(std::int64_t local) const {
    const double x = static_cast<double>(local - s_.offset);
    return x - x * s_.drift / (1 + s_.drift);
  }
  // The slope of (server - local) against local time, in ppm.
  double true_drift_ppm() const { return (1 / (1 + s_.drift) - 1) * 1e6; }

  Result run() {
    ClockEstimator clock(s_.options);
    Result r;
    r.true_drift = true_drift_ppm();
    const std::int64_t start = local_at(10 * 86400.0 * kSecond);  // the server has been up 10 days
    std::int64_t send = start;
    std::int64_t checked_to = start;
    auto later = [](const ClockSample& a, const ClockSample& b) { return a.t4 > b.t4; };
    std::priority_queue<ClockSample, std::vector<ClockSample>, decltype(later)> in_flight(later);

    auto deliver = [&](const ClockSample& sample) {
      sweep(clock, checked_to, sample.t4, start, r);
      checked_to = sample.t4;
      const bool was_ready = clock.ready();
      const std::int64_t before = clock.to_server(sample.t4);
      clock.add(sample);
      // A new sample changes what is shown at its arrival by at most rounding, unless it steps.
      if (was_ready && std::llabs(clock.to_server(sample.t4) - before) > 2) ++r.steps;
      if (sample.t4 - start >= 60 * kSecond)
        r.max_drift_error = std::max(r.max_drift_error, std::abs(clock.drift_ppm() - r.true_drift));
    };

    while (send < start + s_.duration) {
      while (!in_flight.empty() && in_flight.top().t4 <= send) {
        deliver(in_flight.top());
        in_flight.pop();
      }
      const bool lost = chance(s_.lost_fraction);
      ClockSample sample = exchange(send);
      if (s_.bogus_at >= 0 && send - start >= s_.bogus_at && !bogus_sent_) {
        bogus_sent_ = true;
        sample.t2 += 50 * kMs;
        sample.t3 += 50 * kMs;
      }
      if (!lost) in_flight.push(sample);
      send += clock.next_interval().count();
    }
    while (!in_flight.empty()) {
      deliver(in_flight.top());
      in_flight.pop();
    }
    sweep(clock, checked_to, checked_to + 2 * kSecond, start, r);
    r.samples = clock.sample_count();
    r.final_drift = clock.drift_ppm();
    return r;
  }

 private:
  bool chance(double p) { return p > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < p; }

  ClockSample exchange(std::int64_t t1) {
    const double s1 = server_at(t1);
    const double s2 = s1 + s_.up(rng_);
    const double s3 = s2 + std::uniform_real_distribution<double>(0.02, 0.08)(rng_) * kMs;
    double down = s_.down(rng_);
    if (chance(s_.late_fraction)) down += std::uniform_real_distribution<double>(50, 500)(rng_) * kMs;
    const double s4 = s3 + down;
    return {t1, std::llround(s2), std::llround(s3), local_at(s4)};
  }

  // Checks the estimate at many instants in [from, to), and 50 ms ahead of each (a display
  // asks for the moment its frame will be seen).
  void sweep(const ClockEstimator& clock, std::int64_t from, std::int64_t to, std::int64_t start, Result& r) {
    if (!clock.ready() || to <= from) return;
    constexpr int kPoints = 24;
    for (int k = 0; k < kPoints; ++k) {
      const std::int64_t step = (to - from) / kPoints;
      const std::int64_t t = from + step * k + std::uniform_int_distribution<std::int64_t>(0, step)(rng_);
      check(clock, t, start, r);
      check(clock, t + 50 * kMs, start, r);
    }
  }

  void check(const ClockEstimator& clock, std::int64_t t, std::int64_t start, Result& r) {
    const std::int64_t shown = clock.to_server(t);
    const double error = static_cast<double>(shown) - server_at(t);
    const double bound = static_cast<double>(clock.error_bound(t));
    ++r.checks;
    if (std::abs(error) > bound) ++r.violations;
    r.worst_ratio = std::max(r.worst_ratio, std::abs(error) / bound);
    r.error_overall = std::max(r.error_overall, std::abs(error));
    if (t - start >= kSecond) {
      r.error_burst = std::max(r.error_burst, std::abs(error));
      r.bound_burst = std::max(r.bound_burst, bound);
    }
    if (t - start >= 60 * kSecond) {
      r.error_minute = std::max(r.error_minute, std::abs(error));
      r.bound_minute = std::max(r.bound_minute, bound);
      r.square_sum_minute += error * error;
      ++r.count_minute;
    }
    // Never backwards; over 1 ms it advances 1 ms give or take drift and slew.
    if (clock.to_server(t + 1) < shown) ++r.non_monotonic;
    const double advance = static_cast<double>(clock.to_server(t + kMs) - shown);
    const double allowed = kMs * (s_.options.slew_ppm + std::abs(clock.drift_ppm())) * 1e-6 + 2;
    if (std::abs(advance - kMs) > allowed) ++r.bad_rate;
    if (std::llabs(clock.to_local(shown) - t) > 2 || std::llabs(clock.to_server(clock.to_local(shown)) - shown) > 1)
      ++r.bad_inverse;
  }

  Scenario s_;
  Rng rng_;
  bool bogus_sent_ = false;
};

// Runs a scenario, prints its figures and checks what holds whenever the bound's assumptions
// do (correct timestamps, drift within max_drift_ppm): the truth within the bound, no step.
Result run_and_report(const Scenario& s, bool assumptions_hold = true) {
  Result r = Simulation(s).run();
  std::printf("%-26s %4zu samples | max error from 1 s %7.1f us, from 60 s %7.1f us (rms %6.1f) | max bound from 1 s "
              "%7.1f us, from 60 s %7.1f us | error/bound <= %.2f, %zu of %zu outside | drift %+8.3f ppm (true %+8.3f, "
              "worst error after 60 s %.3f)\n",
              s.name, r.samples, r.error_burst / kUs, r.error_minute / kUs, r.rms_minute() / kUs, r.bound_burst / kUs,
              r.bound_minute / kUs, r.worst_ratio, r.violations, r.checks, r.final_drift, r.true_drift,
              r.max_drift_error);
  INFO(s.name);
  CHECK(r.checks > 20000);
  CHECK(r.non_monotonic == 0);
  CHECK(r.bad_rate == 0);
  CHECK(r.bad_inverse == 0);
  if (assumptions_hold) {
    CHECK(r.violations == 0);
    CHECK(r.steps == 0);
  }
  return r;
}

}  // namespace

TEST_CASE("before any sample the estimator is not ready") {
  ClockEstimator clock;
  CHECK_FALSE(clock.ready());
  CHECK(clock.sample_count() == 0);
  CHECK(clock.next_interval() == std::chrono::milliseconds(30));
}

TEST_CASE("a sample with negative delay is ignored") {
  ClockEstimator clock;
  // The server claims to have spent 5 ms on a 1 ms round trip.
  clock.add({1000 * kMs, 2000 * kMs, 2005 * kMs, 1001 * kMs});
  CHECK_FALSE(clock.ready());
  CHECK(clock.sample_count() == 0);

  clock.add({1000 * kMs, 1500 * kMs, 1500 * kMs + 50'000, 1000 * kMs + 250'000});
  REQUIRE(clock.ready());
  const std::int64_t t = 1001 * kMs;
  const std::int64_t shown = clock.to_server(t);
  const std::int64_t bound = clock.error_bound(t);
  clock.add({1002 * kMs, 9000 * kMs, 9010 * kMs, 1003 * kMs});
  CHECK(clock.sample_count() == 1);
  CHECK(clock.to_server(t) == shown);
  CHECK(clock.error_bound(t) == bound);
}

TEST_CASE("the first samples come in a burst, then at the normal interval") {
  ClockEstimator::Options o = shipped_clock_options();
  o.burst_samples = 3;
  ClockEstimator clock(o);
  std::int64_t t = 0;
  for (int i = 0; i < 3; ++i) {
    CHECK(clock.next_interval() == o.burst_interval);
    clock.add({t, t + 100'000, t + 120'000, t + 220'000});
    t += clock.next_interval().count();
  }
  CHECK(clock.next_interval() == o.interval);
}

TEST_CASE("one sample: the estimate is its offset, the bound half its delay") {
  ClockEstimator clock;
  // Server = client + 7 s; 0.4 ms out, 0.6 ms back: the offset reads 0.1 ms low.
  const std::int64_t t1 = 50 * kSecond;
  clock.add({t1, t1 + 7 * kSecond + 400'000, t1 + 7 * kSecond + 450'000, t1 + 1'050'000});
  CHECK(clock.min_delay_ns() == 1'000'000);
  CHECK(clock.last_delay_ns() == 1'000'000);
  const std::int64_t mid = t1 + 525'000;
  CHECK(clock.offset_ns(mid) == 7 * kSecond - 100'000);
  CHECK(clock.error_bound(mid) >= 500'000);
  CHECK(clock.error_bound(mid) <= 501'000);
  // Drift is unknown: the bound grows by up to max_drift_ppm as time goes by.
  CHECK(clock.error_bound(mid + kSecond) >= 500'000 + 199'000);
  CHECK(clock.drift_ppm() == 0);
}

TEST_CASE("small corrections are slewed, large ones stepped") {
  const std::int64_t t1 = 100 * kSecond;
  SECTION("slewed") {
    ClockEstimator::Options o = shipped_clock_options();
    o.slew_ppm = 500;
    ClockEstimator clock(o);
    // A slow first reply (±10 ms), then a fast one showing the offset is 5 ms higher.
    clock.add({t1, t1 + 10 * kMs, t1 + 10 * kMs, t1 + 20 * kMs});
    const std::int64_t t2 = t1 + 30 * kMs;
    const std::int64_t before = clock.to_server(t2 + 100'000);
    clock.add({t2, t2 + 5 * kMs + 50'000, t2 + 5 * kMs + 50'000, t2 + 100'000});
    const std::int64_t arrival = t2 + 100'000;
    CHECK(std::llabs(clock.to_server(arrival) - before) <= 1);
    // 5 ms at 500 ppm takes 10 s; half of it is applied after 5 s.
    const std::int64_t target = 5 * kMs;  // the new estimate of server - client
    CHECK(std::llabs(clock.offset_ns(arrival + 5 * kSecond) - target / 2) < 200'000);
    CHECK(std::llabs(clock.offset_ns(arrival + 11 * kSecond) - target) < 10'000);
    // The bound covers what is not yet applied.
    CHECK(clock.error_bound(arrival) >= 5 * kMs);
    CHECK(clock.error_bound(arrival + 5 * kSecond) >= 2 * kMs + 500'000);
    // The slewed clock runs 500 ppm fast, never faster.
    const std::int64_t advance = clock.to_server(arrival + kSecond + kMs) - clock.to_server(arrival + kSecond);
    CHECK(advance >= kMs + 499);
    CHECK(advance <= kMs + 500 + 2);
  }
  SECTION("stepped") {
    ClockEstimator clock;
    clock.add({t1, t1 + 50 * kMs, t1 + 50 * kMs, t1 + 100 * kMs});
    const std::int64_t t2 = t1 + 200 * kMs;
    clock.add({t2, t2 + 40 * kMs + 50'000, t2 + 40 * kMs + 50'000, t2 + 100'000});
    CHECK(std::llabs(clock.offset_ns(t2 + 100'000) - 40 * kMs) < 1000);
    CHECK(clock.error_bound(t2 + 100'000) < 100'000);
  }
}

TEST_CASE("to_local inverts to_server") {
  ClockEstimator clock;
  const std::int64_t t1 = 5000 * kSecond;
  clock.add({t1, t1 - 1000 * kSecond + 10 * kMs, t1 - 1000 * kSecond + 10 * kMs, t1 + 20 * kMs});
  const std::int64_t t2 = t1 + 30 * kMs;
  clock.add({t2, t2 - 1000 * kSecond - 3 * kMs + 50'000, t2 - 1000 * kSecond - 3 * kMs + 50'000, t2 + 100'000});
  Rng rng(7);
  for (int i = 0; i < 2000; ++i) {
    const std::int64_t t = t2 + std::uniform_int_distribution<std::int64_t>(-kSecond, 20 * kSecond)(rng);
    const std::int64_t s = clock.to_server(t);
    CHECK(std::llabs(clock.to_local(s) - t) <= 2);
    CHECK(std::llabs(clock.to_server(clock.to_local(s + 17)) - (s + 17)) <= 1);
  }
}

// A quiet wired LAN: 0.1 ms each way plus a short exponential tail.
Scenario clean(const char* name, std::uint64_t seed) {
  Scenario s;
  s.name = name;
  s.seed = seed;
  s.up = exponential_ms(0.1, 0.1);
  s.down = exponential_ms(0.1, 0.1);
  return s;
}

TEST_CASE("constant offsets on a clean link") {
  for (std::int64_t offset : {1000 * kSecond, -1000 * kSecond}) {
    Scenario s = clean(offset > 0 ? "offset +1000 s" : "offset -1000 s", offset > 0 ? 11 : 12);
    s.offset = offset;
    const Result r = run_and_report(s);
    CHECK(r.error_burst < 100 * kUs);
    CHECK(r.error_minute < 50 * kUs);
    CHECK(r.bound_minute < 500 * kUs);
    CHECK(std::abs(r.final_drift) < 3);
  }
  SECTION("wider jitter: 0.1-0.5 ms each way") {
    Scenario s;
    s.name = "offset +1000 s, 0.1-0.5 ms";
    s.seed = 13;
    s.offset = 1000 * kSecond;
    s.up = uniform_ms(0.1, 0.5);
    s.down = uniform_ms(0.1, 0.5);
    const Result r = run_and_report(s);
    CHECK(r.error_burst < 200 * kUs);
    CHECK(r.error_minute < 100 * kUs);
  }
}

TEST_CASE("asymmetric jitter") {
  SECTION("uniform: up 0.1-2 ms, down 0.1-15 ms") {
    Scenario s;
    s.name = "asymmetric uniform";
    s.seed = 21;
    s.offset = 1000 * kSecond;
    s.up = uniform_ms(0.1, 2);
    s.down = uniform_ms(0.1, 15);
    const Result r = run_and_report(s);
    CHECK(r.error_minute < 1000 * kUs);
    CHECK(r.max_drift_error < 20);
  }
  SECTION("exponential: up 0.1 + 0.5 ms, down 0.1 + 4 ms mean") {
    Scenario s;
    s.name = "asymmetric exponential";
    s.seed = 22;
    s.offset = -1000 * kSecond;
    s.up = exponential_ms(0.1, 0.5);
    s.down = exponential_ms(0.1, 4);
    const Result r = run_and_report(s);
    CHECK(r.error_minute < 1000 * kUs);
    CHECK(r.max_drift_error < 20);
  }
}

TEST_CASE("drift") {
  for (double drift : {100e-6, -100e-6}) {
    Scenario s;
    s.name = drift > 0 ? "drift +100 ppm" : "drift -100 ppm";
    s.seed = drift > 0 ? 31 : 32;
    s.drift = drift;
    s.offset = 1000 * kSecond;
    s.up = exponential_ms(0.1, 0.3);
    s.down = exponential_ms(0.1, 0.3);
    const Result r = run_and_report(s);
    CHECK(r.max_drift_error < 3);
    CHECK(r.error_minute < 100 * kUs);
  }
}

TEST_CASE("drift beyond the assumed bound is still measured") {
  // 400 ppm against max_drift_ppm = 200: the bound may fail until the samples contradict
  // the assumption, then the estimator widens it.
  Scenario s = clean("drift +400 ppm (bound 200)", 35);
  s.drift = 400e-6;
  const Result r = run_and_report(s, false);
  CHECK(r.max_drift_error < 3);
  CHECK(r.error_minute < 100 * kUs);
}

TEST_CASE("late replies do not pull the estimate") {
  Scenario s = clean("5% replies 50-500 ms late", 41);
  s.offset = 1000 * kSecond;
  s.late_fraction = 0.05;
  const Result r = run_and_report(s);
  CHECK(r.error_burst < 100 * kUs);
  CHECK(r.error_minute < 50 * kUs);
}

TEST_CASE("lost replies") {
  Scenario s = clean("20% replies lost", 51);
  s.offset = -1000 * kSecond;
  s.lost_fraction = 0.2;
  const Result r = run_and_report(s);
  CHECK(r.error_burst < 100 * kUs);
  CHECK(r.error_minute < 50 * kUs);
}

TEST_CASE("a reply with a wrong server time is outvoted") {
  // Its interval contradicts the rest of the window: the estimator keeps the others.
  Scenario s = clean("one reply 50 ms off", 71);
  s.bogus_at = 120 * kSecond;
  const Result r = run_and_report(s, false);
  CHECK(r.steps == 0);
  CHECK(r.error_minute < 100 * kUs);
}

TEST_CASE("everything at once") {
  Scenario s;
  s.name = "all combined";
  s.seed = 61;
  s.offset = -1000 * kSecond;
  s.drift = 100e-6;
  s.up = uniform_ms(0.1, 2);
  s.down = uniform_ms(0.1, 15);
  s.late_fraction = 0.05;
  s.lost_fraction = 0.2;
  SECTION("default window (256 samples)") {
    const Result r = run_and_report(s);
    CHECK(r.error_minute < 1000 * kUs);
    CHECK(r.max_drift_error < 10);
  }
  SECTION("a short window (64 samples) is less precise but still within its bound") {
    s.name = "all combined, window 64";
    s.options.window = 64;
    const Result r = run_and_report(s);
    CHECK(r.error_minute < 1500 * kUs);
  }
}

TEST_CASE("the estimator's tunables come from their data file: whole and checked") {
  // The shipped file names every option: read over a base with no option set, nothing is
  // left unset (a zero window or interval would make the estimator useless).
  const ClockEstimator::Options& shipped = shipped_clock_options();
  CHECK(shipped.window > 0);
  CHECK(shipped.burst_samples > 0);
  CHECK(shipped.burst_interval.count() > 0);
  CHECK(shipped.interval.count() > 0);
  CHECK(shipped.unsettled_interval.count() > 0);
  CHECK(shipped.settled_bound.count() > 0);
  CHECK(shipped.max_drift_ppm > 0);
  CHECK(shipped.drift_min_span.count() > 0);
  CHECK(shipped.drift_max_uncertainty_ppm > 0);
  CHECK(shipped.slew_ppm > 0);
  CHECK(shipped.step_threshold.count() > 0);
  // The default estimator is the shipped one.
  CHECK(ClockEstimator().next_interval() == shipped.burst_interval);

  SECTION("a file that leaves an option out is refused, naming it") {
    CHECK_THROWS_WITH(clock_options_from(R"({"window": 64})", {}, true), Catch::Contains("\"burst_samples\": missing"));
  }
  SECTION("an override changes that option alone") {
    const auto o = clock_options_from(R"({"window": 64, "slew_ppm": 500})", shipped, false);
    CHECK(o.window == 64);
    CHECK(o.slew_ppm == 500);
    CHECK(o.interval == shipped.interval);
    CHECK(o.step_threshold == shipped.step_threshold);
  }
  SECTION("unknown keys, wrong types and values out of range are refused") {
    CHECK_THROWS_WITH(clock_options_from(R"({"windw": 64})", shipped, false), Catch::Contains("\"windw\": unknown key"));
    CHECK_THROWS_WITH(clock_options_from(R"({"window": "big"})", shipped, false), Catch::Contains("expected a number"));
    CHECK_THROWS_WITH(clock_options_from(R"({"window": 0})", shipped, false), Catch::Contains("\"window\""));
    CHECK_THROWS_WITH(clock_options_from(R"({"interval_ms": 2.5})", shipped, false), Catch::Contains("whole number"));
    CHECK_THROWS_WITH(clock_options_from(R"([1, 2])", shipped, false), Catch::Contains("expected a JSON object"));
  }
}
