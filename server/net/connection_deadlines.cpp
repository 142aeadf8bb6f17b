#include "server/net/connection_deadlines.hpp"

namespace avspeech {

std::optional<ConnectionDeadlines::Clock::time_point> ConnectionDeadlines::next(const SessionLimits& limits) const {
  std::optional<Clock::time_point> due;
  const auto earliest = [&](std::optional<Clock::time_point> t) {
    if (t && (!due || *t < *due)) due = t;
  };
  if (!admitted_) earliest(connected_at_ + limits.hello_timeout);
  if (partial_since_) earliest(*partial_since_ + limits.frame_timeout);
  if (write_since_) earliest(*write_since_ + limits.frame_timeout);
  if (closing_since_) earliest(*closing_since_ + limits.close_timeout);
  return due;
}

ConnectionDeadlines::Expired ConnectionDeadlines::expired(Clock::time_point now, const SessionLimits& limits) const {
  if (closing_since_ && now >= *closing_since_ + limits.close_timeout) return Expired::closing;
  if (!admitted_ && now >= connected_at_ + limits.hello_timeout) return Expired::hello;
  if (partial_since_ && now >= *partial_since_ + limits.frame_timeout) return Expired::frame;
  if (write_since_ && now >= *write_since_ + limits.frame_timeout) return Expired::write;
  return Expired::none;
}

std::optional<DeadlineDrop> deadline_drop(ConnectionDeadlines::Expired expired, const SessionLimits& limits) {
  using Expired = ConnectionDeadlines::Expired;
  switch (expired) {
    case Expired::hello:
      return DeadlineDrop{LogLevel::info, "no hello within " + std::to_string(limits.hello_timeout.count()) + " ms"};
    case Expired::frame:
      return DeadlineDrop{LogLevel::info,
                          "a frame unfinished for " + std::to_string(limits.frame_timeout.count()) + " ms"};
    case Expired::write:
      return DeadlineDrop{LogLevel::warning,
                          "not reading (no progress for " + std::to_string(limits.frame_timeout.count()) + " ms)"};
    case Expired::closing:
    case Expired::none: break;
  }
  return std::nullopt;
}

}  // namespace avspeech
