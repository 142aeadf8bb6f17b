#include "server/fleet/seen_commands.hpp"

namespace avspeech::fleet {

bool SeenCommands::first_time(const std::string& id) {
  if (id.empty()) return true;
  const auto [it, inserted] = ids_.insert(id);
  if (!inserted) return false;
  order_.push_back(*it);
  bytes_ += id.size();
  while (order_.size() > 1 && (order_.size() > capacity_ || bytes_ > max_bytes_)) forget_oldest();
  return true;
}

void SeenCommands::forget_oldest() {
  bytes_ -= order_.front().size();
  ids_.erase(std::string(order_.front()));
  order_.pop_front();
}

}  // namespace avspeech::fleet
