#pragma once
// The ids of the last commands a kiosk ran, so that a command the broker delivers again
// (MQTT's QoS 1 is "at least once") is not run twice. Bounded: the oldest are forgotten.
#include <cstddef>
#include <deque>
#include <string>
#include <unordered_set>

namespace avspeech::fleet {

class SeenCommands {
 public:
  explicit SeenCommands(std::size_t capacity) : capacity_(capacity) {}
  // True the first time `id` is offered, false for a repeat. Empty ids are never repeats.
  bool first_time(const std::string& id);

 private:
  std::size_t capacity_;
  std::deque<std::string> order_;
  std::unordered_set<std::string> ids_;
};

}  // namespace avspeech::fleet
