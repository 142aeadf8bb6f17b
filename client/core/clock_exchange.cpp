#include "client/core/clock_exchange.hpp"

#include <algorithm>

namespace avspeech {
namespace {

// Clock requests remembered while their replies are awaited: more unanswered than this
// means replies are being lost, and the oldest are given up.
constexpr std::size_t kMaxUnansweredClockRequests = 16;

}  // namespace

void ClockExchange::connected() {
  warmed_up_ = false;
  next_ns_.reset();
  unanswered_.clear();
  // The first exchange goes with the hello: the estimate is ready by the welcome.
  due_ = options_.keep;
}

void ClockExchange::tick(std::int64_t now_ns) {
  if (next_ns_ && now_ns >= *next_ns_) {
    due_ = true;
    next_ns_.reset();
  }
}

std::optional<ClockExchange::Request> ClockExchange::take_due(
    std::int64_t now_ns, const std::function<std::chrono::nanoseconds()>& next_interval) {
  if (!due_) return std::nullopt;
  Request request{now_ns, false};  // t1: the last moment before the write
  if (options_.warm_up && !warmed_up_) {
    warmed_up_ = true;
    request.warm_up = true;
  } else {
    due_ = false;
    warmed_up_ = false;
    if (options_.keep) next_ns_ = now_ns + next_interval().count();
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
  return warm_up;
}

}  // namespace avspeech
