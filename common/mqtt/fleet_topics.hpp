#pragma once
// The fleet's MQTT topics, shared by avspeechd (which subscribes and publishes) and the
// tools that command it (avspeech fleet, the Python client). With prefix P (default
// "avspeech"), kiosk K and group G (docs/fleet.md):
//   P/kiosk/K/command   commands for one kiosk
//   P/group/G/command   commands for every kiosk configured into group G
//   P/fleet/command     commands for every kiosk
//   P/kiosk/K/status    retained status; the broker's last will sets it offline
//   P/kiosk/K/events    results, errors and utterance events, with the command's id
//   P/kiosk/K/ha/...    Home Assistant's plain-payload commands and the current word, with
//                       mqtt-ha-discovery (server/fleet/home_assistant_discovery.hpp)
#include <string>
#include <string_view>
#include <vector>

namespace avspeech::mqtt {

class FleetTopics {
 public:
  // Throws std::invalid_argument when the prefix or a name cannot be a topic level
  // (empty, or holding '/', '+', '#' or a NUL).
  explicit FleetTopics(std::string prefix = "avspeech");

  std::string kiosk_command(std::string_view kiosk) const;
  std::string group_command(std::string_view group) const;
  std::string fleet_command() const;
  std::string status(std::string_view kiosk) const;
  std::string all_statuses() const;  // a subscription pattern: every kiosk's status
  std::string events(std::string_view kiosk) const;
  std::string all_events() const;    // every kiosk's events
  // P/kiosk/K/ha/LEAF: a topic of the kiosk's Home Assistant entities ("say", "word", ...).
  std::string home_assistant(std::string_view kiosk, std::string_view leaf) const;

  const std::string& prefix() const { return prefix_; }

 private:
  std::string prefix_;
};

// Throws std::invalid_argument naming `what` when `name` cannot be one topic level.
void check_topic_level(std::string_view name, std::string_view what);
// The same for a prefix of one or more levels ("avspeech", "site/avspeech").
void check_topic_prefix(std::string_view prefix, std::string_view what);

}  // namespace avspeech::mqtt
