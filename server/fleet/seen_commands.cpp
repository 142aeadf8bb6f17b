#include "server/fleet/seen_commands.hpp"

namespace avspeech::fleet {

bool SeenCommands::first_time(const std::string& id) {
  if (id.empty()) return true;
  if (!ids_.insert(id).second) return false;
  order_.push_back(id);
  if (order_.size() > capacity_) {
    ids_.erase(order_.front());
    order_.pop_front();
  }
  return true;
}

}  // namespace avspeech::fleet
