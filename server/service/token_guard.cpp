#include "server/service/token_guard.hpp"

#include <algorithm>

namespace avspeech {

bool tokens_equal(std::string_view given, std::string_view expected) {
  // Every byte of the expected token is compared, whatever `given` is; the length is not a secret.
  unsigned difference = given.size() == expected.size() ? 0u : 1u;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const unsigned char g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    difference |= g ^ static_cast<unsigned char>(expected[i]);
  }
  return difference == 0;
}

std::chrono::milliseconds TokenGuard::failed(const std::string& address, Clock::time_point now) {
  if (failures_.size() >= options_.max_addresses && !failures_.count(address)) {
    const auto oldest = std::min_element(failures_.begin(), failures_.end(), [](const auto& a, const auto& b) {
      return a.second.last_failure < b.second.last_failure;
    });
    failures_.erase(oldest);  // a record forgotten while held: its release finds nothing, harmlessly
  }
  Record& r = failures_[address];
  // A long quiet spell forgives the past.
  if (r.failures > 0 && now - r.last_failure > 2 * options_.max_hold) r.failures = 0;
  r.failures = std::min(r.failures + 1, 1 << 20);
  r.last_failure = now;
  const int over = r.failures - options_.free_attempts;
  if (over <= 0) return std::chrono::milliseconds(0);
  return std::min(options_.first_hold * (std::int64_t{1} << std::min(over - 1, 16)), options_.max_hold);
}

bool TokenGuard::hold(const std::string& address) {
  const auto it = failures_.find(address);
  if (it == failures_.end() || it->second.held >= options_.max_held_per_address) return false;
  ++it->second.held;
  return true;
}

void TokenGuard::released(const std::string& address) {
  const auto it = failures_.find(address);
  if (it != failures_.end() && it->second.held > 0) --it->second.held;
}

}  // namespace avspeech
