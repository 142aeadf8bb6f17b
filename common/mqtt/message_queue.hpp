#pragma once
// A Connection::Handler for tools and tests that wait on their own thread: what arrives is
// queued, and next() waits for it.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>

#include "common/mqtt/mqtt_connection.hpp"

namespace avspeech::mqtt {

class MessageQueue final : public Connection::Handler {
 public:
  void on_connected() override {}
  void on_disconnected(const std::string&, bool) override {}
  void on_message(const Message& m) override {
    {
      std::lock_guard lock(mutex_);
      messages_.push_back(m);
    }
    arrived_.notify_one();
  }

  // The next message, or nullopt at `deadline`.
  std::optional<Message> next(std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lock(mutex_);
    if (!arrived_.wait_until(lock, deadline, [&] { return !messages_.empty(); })) return std::nullopt;
    Message m = std::move(messages_.front());
    messages_.pop_front();
    return m;
  }

 private:
  std::mutex mutex_;
  std::condition_variable arrived_;
  std::deque<Message> messages_;
};

}  // namespace avspeech::mqtt
