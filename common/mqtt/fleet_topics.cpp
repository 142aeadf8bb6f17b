#include "common/mqtt/fleet_topics.hpp"

#include <stdexcept>

namespace avspeech::mqtt {

void check_topic_level(std::string_view name, std::string_view what) {
  if (name.empty()) throw std::invalid_argument(std::string(what) + " is empty");
  if (name.find_first_of(std::string_view("/+#\0", 4)) != std::string_view::npos)
    throw std::invalid_argument(std::string(what) + " \"" + std::string(name) +
                                "\" cannot be an MQTT topic level (no '/', '+', '#')");
}

void check_topic_prefix(std::string_view prefix, std::string_view what) {
  // Several levels ("site/avspeech"), each a valid level.
  const std::string level_name = std::string(what) + "'s level";
  for (;;) {
    const auto slash = prefix.find('/');
    check_topic_level(prefix.substr(0, slash), level_name);
    if (slash == std::string_view::npos) break;
    prefix = prefix.substr(slash + 1);
  }
}

FleetTopics::FleetTopics(std::string prefix) : prefix_(std::move(prefix)) {
  check_topic_prefix(prefix_, "the MQTT topic prefix");
}

std::string FleetTopics::kiosk_command(std::string_view kiosk) const {
  return prefix_ + "/kiosk/" + std::string(kiosk) + "/command";
}
std::string FleetTopics::group_command(std::string_view group) const {
  return prefix_ + "/group/" + std::string(group) + "/command";
}
std::string FleetTopics::fleet_command() const { return prefix_ + "/fleet/command"; }
std::string FleetTopics::status(std::string_view kiosk) const { return prefix_ + "/kiosk/" + std::string(kiosk) + "/status"; }
std::string FleetTopics::all_statuses() const { return prefix_ + "/kiosk/+/status"; }
std::string FleetTopics::events(std::string_view kiosk) const { return prefix_ + "/kiosk/" + std::string(kiosk) + "/events"; }
std::string FleetTopics::all_events() const { return prefix_ + "/kiosk/+/events"; }
std::string FleetTopics::home_assistant(std::string_view kiosk, std::string_view leaf) const {
  return prefix_ + "/kiosk/" + std::string(kiosk) + "/ha/" + std::string(leaf);
}

}  // namespace avspeech::mqtt
