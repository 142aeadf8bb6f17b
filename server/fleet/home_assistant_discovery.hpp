#pragma once
// Home Assistant's MQTT discovery for one kiosk (docs/fleet.md, "Home Assistant"): the
// retained configs that make the kiosk a device in Home Assistant, and what Home
// Assistant's plain payloads on the kiosk's own ha/ topics ask of the speech service.
// Pure functions of the kiosk's name, version and topics, testable without a broker; the
// fleet bridge (fleet_bridge.cpp) publishes, subscribes and submits.
//
// The schema followed, field by field: https://www.home-assistant.io/integrations/mqtt/
// (#mqtt-discovery: topics, device, origin, availability) and each component's page,
// notify.mqtt, sensor.mqtt, select.mqtt and button.mqtt. One config per entity (HA's
// "single component discovery"), so that a Home Assistant older than device-based
// discovery (2024.11) still reads them; notify needs 2024.5.
//
// With prefix H (default "homeassistant"), fleet prefix P, kiosk K and node N (K made fit
// for a discovery topic, node_id()):
//   H/notify/N/say/config          speaks the message      <- P/kiosk/K/ha/say (text)
//   H/sensor/N/state/config        idle, speaking, paused  (from P/kiosk/K/status)
//   H/sensor/N/word/config         the word being spoken   (P/kiosk/K/ha/word)
//   H/select/N/expression/config   the face's expression   <- P/kiosk/K/ha/expression
//   H/button/N/stop/config, pause, resume                  <- P/kiosk/K/ha/stop ... (PRESS)
// Every entity is available while the kiosk's retained status says "online": true, so
// the broker's last will makes them all unavailable.
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "avspeech/v1/protocol.pb.h"
#include "common/mqtt/fleet_topics.hpp"
#include "server/fleet/command_decoder.hpp"

namespace avspeech::fleet::home_assistant {

// What Home Assistant asks on one of the kiosk's command topics.
enum class Action { say, stop, pause, resume, expression };

// The payload of a button press (HA's default for payload_press, set explicitly).
inline constexpr std::string_view kPressPayload = "PRESS";
// Home Assistant's birth message on H/status: it has (re)started and wants the configs.
inline constexpr std::string_view kBirthPayload = "online";

// One retained discovery config.
struct Config {
  std::string topic;
  std::string payload;  // JSON
};

// HA allows only [a-zA-Z0-9_-] in a discovery topic's node_id and object_id. A kiosk name
// of those characters is its own node id; in another, each other byte becomes '_' and a
// hash of the whole name follows ("hall.2" -> "hall_2_3d87d6d2"), so that two names that
// map alike ("hall.2", "hall 2") stay two devices.
std::string node_id(std::string_view kiosk);

// The select's options: the protocol's emotions (the Emotion enum), lower case and
// without the EMOTION_ prefix: "neutral", "happy", ...
std::vector<std::string> expression_options();

// The sensor's states, in order: "idle", "speaking", "paused".
std::vector<std::string> state_options();

class Discovery {
 public:
  // Throws std::invalid_argument when `discovery_prefix` cannot be a topic prefix.
  Discovery(std::string discovery_prefix, const mqtt::FleetTopics& topics, std::string kiosk, std::string version);

  // Every entity's config, to publish retained (QoS 1) at each connect and at HA's birth.
  std::vector<Config> configs() const;

  const std::string& birth_topic() const { return birth_topic_; }  // H/status
  const std::string& word_topic() const { return word_topic_; }    // P/kiosk/K/ha/word
  // The topics to subscribe to for Home Assistant's commands, and what each asks.
  const std::vector<std::pair<std::string, Action>>& command_topics() const { return command_topics_; }
  std::optional<Action> action_of(std::string_view topic) const;
  const std::string& node() const { return node_; }

 private:
  const std::string& topic_of(Action action) const;

  std::string prefix_, kiosk_, version_, node_, status_topic_, word_topic_, birth_topic_;
  std::vector<std::pair<std::string, Action>> command_topics_;
};

// Names an HA command in the events it causes ("ha/say"): HA's payloads carry no id.
std::string command_id(Action action);

// The request `payload` on `action`'s topic asks for, or why not: a text that is empty,
// over `limits.max_command_bytes` or not UTF-8; an expression that is not one of
// expression_options(); a button press whose payload is not kPressPayload.
std::variant<v1::Request, Refusal> request_for(Action action, std::string_view payload, const CommandLimits& limits);

}  // namespace avspeech::fleet::home_assistant
