#pragma once
// One timer for all of a connection's deadlines (ConnectionDeadlines::next): armed for the
// earliest, re-armed only when that changes, so a busy connection does not re-arm it on
// every message. Each Session keeps one.
#include <chrono>
#include <functional>
#include <optional>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

namespace avspeech {

class DeadlineTimer {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;

  explicit DeadlineTimer(const boost::asio::any_io_executor& executor) : timer_(executor) {}

  // `due` none: no deadline. `on_due` runs on the executor when `due` is reached (not when
  // the timer is re-armed or cancelled); it should keep its connection alive.
  void arm(std::optional<TimePoint> due, std::function<void()> on_due) {
    if (due == armed_for_) return;
    armed_for_ = due;
    if (!due) {
      timer_.cancel();
      return;
    }
    timer_.expires_at(*due);
    timer_.async_wait([this, on_due = std::move(on_due)](boost::system::error_code ec) {
      if (ec) return;
      armed_for_.reset();
      on_due();
    });
  }
  void cancel() {
    armed_for_.reset();
    timer_.cancel();
  }

 private:
  boost::asio::steady_timer timer_;
  std::optional<TimePoint> armed_for_;
};

}  // namespace avspeech
