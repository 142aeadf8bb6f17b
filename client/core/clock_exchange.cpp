#include "client/core/clock_exchange.hpp"

#include "common/saturating_time.hpp"

#include <algorithm>

namespace avspeech {
namespace {

// Clock requests remembered while their replies are awaited: more unanswered than this
// means replies are being lost, and the oldest are given up.
constexpr std::size_t kMaxUnansweredClockRequests = 16;
// How long the real request waits for its warm-up's reply before it goes anyway: longer
// than any round trip a display follows a clock over (a reply the server never sent, as a
// flooded client's, must not stop the clock's exchanges).
constexpr std::int64_t kWarmUpReplyWaitNs = 1'000'000'000;

}  // namespace

void ClockExchange::connected() {
  warmed_up_ = false;
  warm_up_t1_.reset();
  warm_up_given_up_ns_.reset();
  next_ns_.reset();
  unanswered_.clear();
  // The first exchange goes with the hello: the estimate is ready by the welcome.
  due_ = options_.keep;
}

std::optional<std::int64_t> ClockExchange::next_tick_ns() const {
  if (warm_up_given_up_ns_ && (!next_ns_ || *warm_up_given_up_ns_ < *next_ns_)) return warm_up_given_up_ns_;
  return next_ns_;
}

void ClockExchange::tick(std::int64_t now_ns) {
  if (next_ns_ && now_ns >= *next_ns_) {
    due_ = true;
    next_ns_.reset();
  }
  if (warm_up_given_up_ns_ && now_ns >= *warm_up_given_up_ns_) {
    warm_up_t1_.reset();
    warm_up_given_up_ns_.reset();
    due_ = true;
  }
}

std::optional<ClockExchange::Request> ClockExchange::take_due(
    std::int64_t now_ns, const std::function<std::chrono::nanoseconds()>& next_interval) {
  if (!due_) return std::nullopt;
  Request request{now_ns, false};  // t1: the last moment before the write
  if (options_.warm_up && !warmed_up_) {
    warmed_up_ = true;
    request.warm_up = true;
    due_ = false;  // until its reply is in
    warm_up_t1_ = now_ns;
    warm_up_given_up_ns_ = saturating_add(now_ns, kWarmUpReplyWaitNs);
  } else {
    due_ = false;
    warmed_up_ = false;
    warm_up_t1_.reset();
    warm_up_given_up_ns_.reset();
    if (options_.keep) next_ns_ = saturating_add(now_ns, next_interval().count());
  }
  unanswered_.push_back(request);
  while (unanswered_.size() > kMaxUnansweredClockRequests) unanswered_.pop_front();
  return request;
}

std::optional<bool> ClockExchange::answer(std::int64_t t1) {
  const auto sent = std::find_if(unanswered_.begin(), unanswered_.end(), [&](const Request& r) { return r.t1 == t1; });
  if (sent == unanswered_.end()) return std::nullopt;
  const bool warm_up = sent->warm_up;
  unanswered_.erase(unanswered_.begin(), std::next(sent));
  if (warm_up && warm_up_t1_ == t1) {  // the real request now goes down a warm, empty path
    warm_up_t1_.reset();
    warm_up_given_up_ns_.reset();
    due_ = true;
  }
  return warm_up;
}

}  // namespace avspeech
