#pragma once
// The ids of the last commands a kiosk ran, so that a command the broker delivers again
// (MQTT's QoS 1 is "at least once") is not run twice. Bounded in count and in bytes (ids
// come from anyone who may publish on the broker): the oldest are forgotten first. Each id
// is kept once; the order of arrival points into the set.
#include <cstddef>
#include <deque>
#include <string>
#include <string_view>
#include <unordered_set>

namespace avspeech::fleet {

class SeenCommands {
 public:
  SeenCommands(std::size_t capacity, std::size_t max_bytes) : capacity_(capacity), max_bytes_(max_bytes) {}
  // True the first time `id` is offered, false for a repeat. Empty ids are never repeats.
  bool first_time(const std::string& id);

  std::size_t size() const { return ids_.size(); }
  std::size_t bytes() const { return bytes_; }  // of the ids kept

 private:
  void forget_oldest();

  std::size_t capacity_, max_bytes_;
  std::size_t bytes_ = 0;
  // A node-based set: its elements stay where they are when it rehashes, so the views in
  // order_ stay valid until their id is erased.
  std::unordered_set<std::string> ids_;
  std::deque<std::string_view> order_;
};

}  // namespace avspeech::fleet
