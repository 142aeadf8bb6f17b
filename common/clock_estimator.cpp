#include "common/clock_estimator.hpp"

#include "common/clock_options.hpp"
#include "common/saturating_time.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace avspeech {
namespace {

constexpr double kNsPerSecond = 1e9;
// Drift allowed when the samples contradict the assumed bound (max_drift_ppm), in ppm.
constexpr double kFallbackDriftPpm = 5000;
// Once drift is measured, the offset estimate considers drifts within this fraction of the
// consistent range around the drift estimate.
constexpr double kDriftBand = 0.25;

struct Point {
  double x, y;  // offset at the anchor (ns, relative to the base), drift (ns per second)
};
using Polygon = std::vector<Point>;

// The part of the convex polygon where a*x + b*y <= c (Sutherland-Hodgman, one edge).
Polygon clip(const Polygon& polygon, double a, double b, double c) {
  constexpr double tolerance = 1e-6;  // ns: points this close to the line count as inside
  Polygon out;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point& p = polygon[i];
    const Point& q = polygon[(i + 1) % n];
    const double fp = a * p.x + b * p.y - c;
    const double fq = a * q.x + b * q.y - c;
    if (fp <= tolerance) out.push_back(p);
    if ((fp <= tolerance) != (fq <= tolerance)) {
      const double k = std::clamp(fp / (fp - fq), 0.0, 1.0);
      out.push_back({p.x + k * (q.x - p.x), p.y + k * (q.y - p.y)});
    }
  }
  // Drop repeated corners (a line through a corner adds it twice).
  Polygon unique;
  for (const Point& p : out) {
    if (!unique.empty() && std::abs(p.x - unique.back().x) < 1e-9 && std::abs(p.y - unique.back().y) < 1e-12) continue;
    unique.push_back(p);
  }
  while (unique.size() > 1 && std::abs(unique.front().x - unique.back().x) < 1e-9 &&
         std::abs(unique.front().y - unique.back().y) < 1e-12)
    unique.pop_back();
  return unique;
}

// One sample's constraint: lo <= x + y * s <= hi.
struct Strip {
  double s, lo, hi;
  std::int64_t delay;
};

// The (offset, drift) pairs consistent with the strips and |drift| <= max_drift, taking the
// strips in `order` and skipping any that contradicts those already taken.
struct Region {
  Polygon polygon;
  std::size_t skipped = 0;
};

Region intersect(const std::vector<Strip>& strips, const std::vector<std::size_t>& order, double max_drift) {
  Region r;
  const Strip& first = strips[order.front()];
  const double spread = max_drift * std::abs(first.s);
  const double x0 = first.lo - spread, x1 = first.hi + spread;
  r.polygon = {{x0, -max_drift}, {x1, -max_drift}, {x1, max_drift}, {x0, max_drift}};
  for (std::size_t i : order) {
    const Strip& strip = strips[i];
    Polygon p = clip(clip(r.polygon, 1, strip.s, strip.hi), -1, -strip.s, -strip.lo);
    if (p.empty()) {
      ++r.skipped;
      continue;
    }
    r.polygon = std::move(p);
  }
  return r;
}

// With correct timestamps and drift within the assumed bound, every strip is consistent and
// the order does not matter. Otherwise keep the largest consistent set found by three greedy
// orders: tightest first (one bad sample among good ones), tightest first but the newest last
// (a bad newcomer), newest first (the clock changed rate); within the bound if possible.
Region consistent_region(const std::vector<Strip>& strips, double max_drift) {
  std::vector<std::size_t> by_delay(strips.size());
  std::iota(by_delay.begin(), by_delay.end(), std::size_t{0});
  std::stable_sort(by_delay.begin(), by_delay.end(), [&](std::size_t a, std::size_t b) {
    return strips[a].delay < strips[b].delay || (strips[a].delay == strips[b].delay && strips[a].s > strips[b].s);
  });
  Region best = intersect(strips, by_delay, max_drift);
  if (best.skipped == 0) return best;

  std::vector<std::size_t> newest_last = by_delay, by_age = by_delay;
  const auto newest = std::max_element(newest_last.begin(), newest_last.end(),
                                       [&](std::size_t a, std::size_t b) { return strips[a].s < strips[b].s; });
  std::rotate(newest, newest + 1, newest_last.end());
  std::stable_sort(by_age.begin(), by_age.end(),
                   [&](std::size_t a, std::size_t b) { return strips[a].s > strips[b].s; });
  for (double bound : {max_drift, kFallbackDriftPpm * 1000}) {
    for (const auto* order : {&by_delay, &newest_last, &by_age}) {
      if (bound == max_drift && order == &by_delay) continue;  // already tried
      Region r = intersect(strips, *order, bound);
      if (r.skipped < best.skipped) best = std::move(r);
      if (best.skipped == 0) return best;
    }
  }
  return best;
}

// The centre of mass of a convex polygon (of its corners if it has no area).
Point centroid(const Polygon& p) {
  const Point o = p.front();  // work relative to a corner, for precision
  double area = 0, cx = 0, cy = 0;
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    const double ax = p[i].x - o.x, ay = p[i].y - o.y, bx = p[i + 1].x - o.x, by = p[i + 1].y - o.y;
    const double cross = ax * by - bx * ay;
    area += cross;
    cx += (ax + bx) * cross;
    cy += (ay + by) * cross;
  }
  if (std::abs(area) < 1e-6) {
    Point mean{0, 0};
    for (const Point& q : p) mean = {mean.x + (q.x - o.x), mean.y + (q.y - o.y)};
    const auto n = static_cast<double>(p.size());
    return {o.x + mean.x / n, o.y + mean.y / n};
  }
  return {o.x + cx / (3 * area), o.y + cy / (3 * area)};
}

// The server's timestamps (t2, t3) may be any int64. A sample whose differences would
// overflow, or that puts the server's clock more than about 36 years from the client's (no
// two steady clocks are that far apart), cannot be true and is dropped, so the arithmetic
// on the window below stays far inside int64.
bool plausible(const ClockSample& s) {
  constexpr std::int64_t kFar = std::int64_t{1} << 60;
  const auto within = [](std::int64_t a, std::int64_t b) {
    std::int64_t d = 0;
    return !__builtin_sub_overflow(a, b, &d) && d > -kFar && d < kFar;
  };
  return within(s.t4, s.t1) && within(s.t3, s.t2) && within(s.t2, s.t1) && within(s.t3, s.t4);
}

}  // namespace

ClockEstimator::ClockEstimator() : ClockEstimator(shipped_clock_options()) {}

ClockEstimator::ClockEstimator(Options options)
    : options_(options), slew_rate_(std::clamp(options.slew_ppm * 1e-6, 0.0, 0.5)) {
  options_.window = std::max<std::size_t>(options_.window, 1);
}

void ClockEstimator::add(const ClockSample& sample) {
  if (!plausible(sample) || sample.delay() < 0) return;
  const bool had_estimate = ready();
  // What to_server() shows at the reply's arrival, before this sample is taken into account.
  const std::int64_t shown_base = base_;
  const double shown = had_estimate ? line_offset(sample.t4) - pending(sample.t4) : 0;

  window_.push_back({sample.t1 + (sample.t4 - sample.t1) / 2, (sample.t2 - sample.t1) + (sample.t3 - sample.t4),
                     sample.delay(), sample.t3 - sample.t2});
  while (window_.size() > options_.window) window_.pop_front();
  ++accepted_;
  last_delay_ = sample.delay();
  estimate();

  slew_from_ = sample.t4;
  correction_ = 0;
  if (!had_estimate) return;  // the first sample steps
  const double jump = static_cast<double>(base_ - shown_base) + line_offset(sample.t4) - shown;
  const double step = static_cast<double>(std::chrono::nanoseconds(options_.step_threshold).count());
  if (std::abs(jump) <= step) correction_ = jump;
}

void ClockEstimator::estimate() {
  // Replies can arrive out of order: anchor at the latest exchange, not the last added.
  const auto [oldest, newest] =
      std::minmax_element(window_.begin(), window_.end(), [](const Kept& a, const Kept& b) { return a.mid < b.mid; });
  base_ = newest->offset2 / 2;
  anchor_ = newest->mid;
  const auto span = std::chrono::nanoseconds(newest->mid - oldest->mid);
  const double max_drift_fraction = options_.max_drift_ppm * 1e-6;

  std::vector<Strip> strips;
  strips.reserve(window_.size());
  for (const Kept& k : window_) {
    // The truth at the midpoint lies within offset ± delay/2, widened by what the drift can do
    // during the exchange itself and by a nanosecond of rounding.
    const double half = static_cast<double>(k.delay) / 2 * (1 + max_drift_fraction) +
                        std::abs(static_cast<double>(k.turnaround)) * max_drift_fraction + 1;
    const double centre = static_cast<double>(k.offset2 - 2 * base_) / 2;
    strips.push_back({static_cast<double>(k.mid - anchor_) / kNsPerSecond, centre - half, centre + half, k.delay});
  }
  const Region region = consistent_region(strips, options_.max_drift_ppm * 1000);
  const Polygon& p = region.polygon;

  double lo_drift = p.front().y, hi_drift = lo_drift;
  for (const Point& q : p) {
    lo_drift = std::min(lo_drift, q.y);
    hi_drift = std::max(hi_drift, q.y);
  }
  // The drift: the centre of mass of the consistent region, once the window is long enough and
  // the samples precise enough to measure it; until then the consistent drift nearest 0 (real
  // clocks drift little, and the centroid of a wide region wanders with every sample).
  const bool measured = span >= options_.drift_min_span &&
                        (hi_drift - lo_drift) / 2 <= options_.drift_max_uncertainty_ppm * 1000;
  drift_ = std::clamp(measured ? centroid(p).y : 0.0, lo_drift, hi_drift);
  // The offset: the middle of the consistent offsets, over drifts near the estimate once it is
  // measured (older samples then count fully), over all consistent drifts before.
  Polygon near = p;
  if (measured) {
    const double band = kDriftBand * (hi_drift - lo_drift) / 2;
    near = clip(clip(p, 0, 1, drift_ + band), 0, -1, -(drift_ - band));
    if (near.empty()) near = p;
  }
  double lo_offset = near.front().x, hi_offset = lo_offset;
  for (const Point& q : near) {
    lo_offset = std::min(lo_offset, q.x);
    hi_offset = std::max(hi_offset, q.x);
  }
  offset_ = (lo_offset + hi_offset) / 2;
  // The bound: the farthest corner of the whole region from the estimate, at any time.
  corners_.clear();
  for (const Point& q : p) corners_.push_back({q.x - offset_, q.y - drift_});
}

double ClockEstimator::line_offset(std::int64_t local_ns) const {
  return offset_ + drift_ * (static_cast<double>(saturating_sub(local_ns, anchor_)) / kNsPerSecond);
}

double ClockEstimator::pending(std::int64_t local_ns) const {
  if (local_ns <= slew_from_) return correction_;
  const double left = std::abs(correction_) - slew_rate_ * static_cast<double>(saturating_sub(local_ns, slew_from_));
  return left <= 0 ? 0 : std::copysign(left, correction_);
}

double ClockEstimator::slope(std::int64_t local_ns) const {
  double s = drift_ / kNsPerSecond;
  if (local_ns > slew_from_ && pending(local_ns) != 0) s += correction_ > 0 ? slew_rate_ : -slew_rate_;
  return s;
}

bool ClockEstimator::ready() const { return !window_.empty(); }

std::size_t ClockEstimator::sample_count() const { return accepted_; }

std::int64_t ClockEstimator::to_server(std::int64_t local_ns) const {
  if (!ready()) return local_ns;
  return saturating_add(saturating_add(local_ns, base_), saturating_round(line_offset(local_ns) - pending(local_ns)));
}

std::int64_t ClockEstimator::to_local(std::int64_t server_ns) const {
  if (!ready()) return server_ns;
  // Newton's method on a piecewise-linear function whose slope is within a fraction of 1.
  // `server_ns` may be any int64 (an anchor from the server): every step saturates.
  std::int64_t t = saturating_sub(saturating_sub(server_ns, base_), saturating_round(offset_));
  for (int i = 0; i < 8; ++i) {
    const std::int64_t error = saturating_sub(to_server(t), server_ns);
    if (error == 0) break;
    const std::int64_t step = saturating_round(static_cast<double>(error) / (1 + slope(t)));
    t = saturating_sub(t, step != 0 ? step : (error > 0 ? 1 : -1));
  }
  return t;
}

std::int64_t ClockEstimator::error_bound(std::int64_t local_ns) const {
  if (!ready()) return std::numeric_limits<std::int64_t>::max();
  const double s = static_cast<double>(saturating_sub(local_ns, anchor_)) / kNsPerSecond;
  double worst = 0;
  for (const Corner& c : corners_) worst = std::max(worst, std::abs(c.offset + c.drift * s));
  // + 1 ns for the rounding of to_server().
  return saturating_round(std::ceil(worst + std::abs(pending(local_ns)) + 1));
}

double ClockEstimator::drift_ppm() const { return drift_ / 1000; }

double ClockEstimator::drift_uncertainty_ppm() const {
  double worst = 0;
  for (const Corner& c : corners_) worst = std::max(worst, std::abs(c.drift));
  return worst / 1000;
}

std::int64_t ClockEstimator::min_delay_ns() const {
  if (window_.empty()) return 0;
  const auto by_delay = [](const Kept& a, const Kept& b) { return a.delay < b.delay; };
  return std::min_element(window_.begin(), window_.end(), by_delay)->delay;
}

std::int64_t ClockEstimator::last_delay_ns() const { return last_delay_; }

std::chrono::nanoseconds ClockEstimator::next_interval() const {
  if (accepted_ < static_cast<std::size_t>(std::max(options_.burst_samples, 0))) return options_.burst_interval;
  if (error_bound(anchor_) > std::chrono::nanoseconds(options_.settled_bound).count()) return options_.unsettled_interval;
  return options_.interval;
}

}  // namespace avspeech
