#pragma once
// Estimates the server's clock from a client's, from NTP-style four-timestamp exchanges:
// t1 client send, t2 server receive, t3 server send, t4 client receive (integer ns).
// Offset and drift come from the minimum-delay samples of a sliding window; every answer
// carries an error bound that the true server time lies within; small corrections are
// slewed, never stepped, so the estimate a display draws from never jumps.
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "common/saturating_time.hpp"

namespace avspeech {

// t2 and t3 come from the server and may be any int64: the differences saturate.
struct ClockSample {
  std::int64_t t1 = 0, t2 = 0, t3 = 0, t4 = 0;
  std::int64_t delay() const { return saturating_sub(saturating_sub(t4, t1), saturating_sub(t3, t2)); }
  // server - client, at the exchange's midpoint
  std::int64_t offset() const { return saturating_add(saturating_sub(t2, t1), saturating_sub(t3, t4)) / 2; }
};

class ClockEstimator {
 public:
  // The values and their reasons are in data/clock/estimator.json (shipped_clock_options(),
  // common/clock_options.hpp), not here.
  struct Options {
    std::size_t window = 0;                        // samples kept
    int burst_samples = 0;                         // sampled quickly at the start
    std::chrono::milliseconds burst_interval{};
    std::chrono::milliseconds interval{};          // then this often, once settled
    std::chrono::milliseconds unsettled_interval{};  // this often while the bound is wider than
    std::chrono::microseconds settled_bound{};       //   this (a jittery network needs more samples)
    double max_drift_ppm = 0;                      // assumed bound before drift is measured
    std::chrono::seconds drift_min_span{};         // window span needed to measure drift
    double drift_max_uncertainty_ppm = 0;          // wider consistent drifts: take the one nearest 0
    double slew_ppm = 0;                           // how fast corrections are applied
    std::chrono::milliseconds step_threshold{};    // larger corrections step at once
  };

  ClockEstimator();  // with the shipped options
  explicit ClockEstimator(Options options);

  void add(const ClockSample& sample);  // samples with negative delay (bad timestamps) are dropped
  bool ready() const;                   // at least one sample
  std::size_t sample_count() const;     // samples accepted so far (the window keeps the last `window`)

  // Server time for client time `local_ns`, and the bound on its error (both ns). The bound
  // holds for correct timestamps and a drift within max_drift_ppm that is constant over the
  // window. Before the first sample to_server() returns `local_ns` and the bound is INT64_MAX.
  std::int64_t to_server(std::int64_t local_ns) const;
  std::int64_t to_local(std::int64_t server_ns) const;
  std::int64_t error_bound(std::int64_t local_ns) const;

  std::int64_t offset_ns(std::int64_t local_ns) const { return to_server(local_ns) - local_ns; }
  // How fast offset_ns() changes: server rate relative to the client's, minus one, in ppm
  // (a client clock running 100 ppm fast reads about -100).
  double drift_ppm() const;
  // The drifts consistent with every sample lie within drift_ppm() ± this.
  double drift_uncertainty_ppm() const;
  std::int64_t min_delay_ns() const;  // the smallest round trip in the window
  std::int64_t last_delay_ns() const;

  // How long to wait before the next exchange.
  std::chrono::nanoseconds next_interval() const;

 private:
  // A sample as kept in the window.
  struct Kept {
    std::int64_t mid;         // client time halfway between t1 and t4
    std::int64_t offset2;     // twice the sample's offset, exact: (t2 - t1) + (t3 - t4)
    std::int64_t delay;       // round trip minus the server's turnaround
    std::int64_t turnaround;  // t3 - t2
  };
  // A corner of the region of (offset, drift) pairs consistent with the window, relative to
  // the estimate: offset in ns at anchor_, drift in ns per second.
  struct Corner {
    double offset, drift;
  };

  void estimate();
  double line_offset(std::int64_t local_ns) const;   // the estimate's offset minus base_, ns
  double pending(std::int64_t local_ns) const;       // correction not yet applied, ns
  double slope(std::int64_t local_ns) const;         // d(to_server)/d(local) - 1 at local_ns

  Options options_;
  double slew_rate_ = 0;  // ns per ns
  std::deque<Kept> window_;
  std::size_t accepted_ = 0;
  std::int64_t last_delay_ = 0;

  // The estimate: server - client = base_ + offset_ + drift_ * (t - anchor_) / 1 s, and the
  // truth lies within max over corners_ of |corner.offset + corner.drift * (t - anchor_) / 1 s|.
  std::int64_t base_ = 0;
  std::int64_t anchor_ = 0;
  double offset_ = 0;
  double drift_ = 0;  // ns per second
  std::vector<Corner> corners_;

  // What to_server() returns lags the estimate by `correction_` (ns) up to `slew_from_`, then
  // the lag shrinks towards zero at slew_rate_.
  double correction_ = 0;
  std::int64_t slew_from_ = 0;
};

}  // namespace avspeech
