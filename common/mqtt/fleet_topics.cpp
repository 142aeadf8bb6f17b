#include "common/mqtt/fleet_topics.hpp"

#include <stdexcept>

namespace avspeech::mqtt {

void check_topic_level(std::string_view name, std::string_view what) {
  if (name.empty()) throw std::invalid_argument(std::string(what) + " is empty");
  if (name.find_first_of(std::string_view("/+#\0", 4)) != std::string_view::npos)
    throw std::invalid_argument(std::string(what) + " \"" + std::string(name) +
                                "\" cannot be an MQTT topic level (no '/', '+', '#')");
}

FleetTopics::FleetTopics(std::string prefix) : prefix_(std::move(prefix)) {
  // The prefix may have several levels ("site/avspeech"), each a valid level.
  std::string_view rest = prefix_;
  for (;;) {
    const auto slash = rest.find('/');
    check_topic_level(rest.substr(0, slash), "the MQTT topic prefix's level");
    if (slash == std::string_view::npos) break;
    rest = rest.substr(slash + 1);
  }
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

}  // namespace avspeech::mqtt
