// Home Assistant's discovery configs and commands, without a broker
// (server/fleet/home_assistant_discovery.hpp): node ids fit for a discovery topic, every
// entity's topics and the fields its component needs, and what HA's plain payloads become.
// tests/test_home_assistant.cpp checks the same configs through a real broker against
// HA's documented schema.
// ctest-labels: fleet
// ctest-link: avspeech_fleet;nlohmann_json::nlohmann_json
#include <catch2/catch.hpp>

#include <cctype>
#include <map>
#include <regex>
#include <set>

#include <nlohmann/json.hpp>

#include "server/fleet/home_assistant_discovery.hpp"

using namespace avspeech;
using namespace avspeech::fleet::home_assistant;
using fleet::Refusal;
using nlohmann::json;

namespace {

std::string upper(std::string text) {
  for (auto& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

bool fits_discovery_topic(const std::string& id) { return std::regex_match(id, std::regex("[a-zA-Z0-9_-]+")); }

// The configs of kiosk `kiosk`, by discovery topic.
std::map<std::string, json> configs_of(const std::string& kiosk, const std::string& prefix = "homeassistant") {
  const Discovery discovery(prefix, mqtt::FleetTopics("avspeech"), kiosk, "0.1.0");
  std::map<std::string, json> out;
  for (const auto& c : discovery.configs()) out[c.topic] = json::parse(c.payload);
  return out;
}

v1::Request accepted(Action action, std::string_view payload) {
  auto r = request_for(action, payload, {});
  REQUIRE(std::holds_alternative<v1::Request>(r));
  return std::get<v1::Request>(r);
}

Refusal refused(Action action, std::string_view payload, fleet::CommandLimits limits = {}) {
  auto r = request_for(action, payload, limits);
  REQUIRE(std::holds_alternative<Refusal>(r));
  return std::get<Refusal>(r);
}

}  // namespace

TEST_CASE("node ids: a name of [a-zA-Z0-9_-] stays itself; another is mapped and told apart by a hash") {
  CHECK(node_id("hall") == "hall");
  CHECK(node_id("Hall_2-east") == "Hall_2-east");
  // FNV-1a of the whole name, the same in every build.
  CHECK(node_id("hall.2") == "hall_2_3d87d6d2");
  const std::vector<std::string> names = {"hall.2", "hall 2", "hall/2", "hall_2", "café", "Ünter den Linden", "a+b",
                                          "#", ".", ""};
  std::set<std::string> nodes;
  for (const auto& name : names) {
    INFO(name);
    const std::string node = node_id(name);
    CHECK(fits_discovery_topic(node));
    nodes.insert(node);
  }
  CHECK(nodes.size() == names.size());  // no two kiosks on one device
  CHECK(node_id("café") == node_id("café"));
}

TEST_CASE("the configs: one per entity, under PREFIX/COMPONENT/NODE/OBJECT/config, each with its component's fields") {
  const auto configs = configs_of("hall");
  std::set<std::string> topics;
  for (const auto& [topic, config] : configs) topics.insert(topic);
  CHECK(topics == std::set<std::string>{"homeassistant/notify/hall/say/config", "homeassistant/sensor/hall/state/config",
                                        "homeassistant/sensor/hall/word/config",
                                        "homeassistant/select/hall/expression/config",
                                        "homeassistant/button/hall/stop/config", "homeassistant/button/hall/pause/config",
                                        "homeassistant/button/hall/resume/config"});
  std::set<std::string> unique_ids;
  for (const auto& [topic, config] : configs) {
    INFO(topic << " " << config.dump());
    unique_ids.insert(config.at("unique_id").get<std::string>());
    CHECK(config.at("name").is_string());
    CHECK(config.at("qos") == 1);
    // One device for all of them, the kiosk.
    CHECK(config.at("device").at("identifiers") == json::array({"avspeech_hall"}));
    CHECK(config.at("device").at("name") == "hall");
    CHECK(config.at("device").at("sw_version") == "0.1.0");
    CHECK(config.at("origin").at("name") == "avspeechd");
    // Available while the retained status says so: the last will makes them unavailable.
    REQUIRE(config.at("availability").size() == 1);
    CHECK(config.at("availability")[0].at("topic") == "avspeech/kiosk/hall/status");
    CHECK(config.at("availability")[0].at("value_template").get<std::string>().find("value_json.online") !=
          std::string::npos);
  }
  CHECK(unique_ids.size() == configs.size());

  const json& say = configs.at("homeassistant/notify/hall/say/config");
  CHECK(say.at("command_topic") == "avspeech/kiosk/hall/ha/say");

  const json& state = configs.at("homeassistant/sensor/hall/state/config");
  CHECK(state.at("state_topic") == "avspeech/kiosk/hall/status");
  CHECK(state.at("device_class") == "enum");
  CHECK(state.at("options") == json::array({"idle", "speaking", "paused"}));
  const std::string state_template = state.at("value_template");
  for (const char* name : {"PLAYBACK_STOPPED", "PLAYBACK_PLAYING", "PLAYBACK_PAUSED", "PLAYBACK_STALLED"})
    CHECK(state_template.find(name) != std::string::npos);

  CHECK(configs.at("homeassistant/sensor/hall/word/config").at("state_topic") == "avspeech/kiosk/hall/ha/word");

  const json& expression = configs.at("homeassistant/select/hall/expression/config");
  CHECK(expression.at("command_topic") == "avspeech/kiosk/hall/ha/expression");
  CHECK(expression.at("state_topic") == "avspeech/kiosk/hall/status");
  CHECK(expression.at("options") ==
        json::array({"neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised"}));

  for (const char* button : {"stop", "pause", "resume"}) {
    const json& b = configs.at(std::string("homeassistant/button/hall/") + button + "/config");
    CHECK(b.at("command_topic") == std::string("avspeech/kiosk/hall/ha/") + button);
    CHECK(b.at("payload_press") == "PRESS");
  }
}

TEST_CASE("a kiosk name that is no node id: mapped in the topics and ids, kept as it is in the device's name") {
  const std::string node = node_id("Front hall");
  for (const auto& [topic, config] : configs_of("Front hall", "site/ha")) {
    INFO(topic);
    CHECK(topic.starts_with("site/ha/"));
    CHECK(topic.find("/" + node + "/") != std::string::npos);
    CHECK(config.at("unique_id").get<std::string>().find(node) != std::string::npos);
    CHECK(config.at("device").at("name") == "Front hall");
    // The fleet's own topics keep the kiosk's name: that is what the kiosk subscribes to.
    CHECK(config.at("availability")[0].at("topic") == "avspeech/kiosk/Front hall/status");
  }
  CHECK_THROWS_AS(Discovery("home#assistant", mqtt::FleetTopics(), "hall", "0.1.0"), std::invalid_argument);
  CHECK_THROWS_AS(Discovery("", mqtt::FleetTopics(), "hall", "0.1.0"), std::invalid_argument);
}

TEST_CASE("the expressions offered are the protocol's emotions") {
  const auto options = expression_options();
  REQUIRE(options.size() == static_cast<std::size_t>(v1::Emotion_descriptor()->value_count()));
  for (const auto& option : options) {
    INFO(option);
    const v1::Request r = accepted(Action::expression, option);
    CHECK(v1::Emotion_Name(r.set_expression().emotion()) == "EMOTION_" + upper(option));
    CHECK(r.set_expression().intensity_percent() == 100);
  }
}

TEST_CASE("HA's payloads become requests; empty, huge, malformed and unknown ones are refused with the action's id") {
  const Discovery discovery("homeassistant", mqtt::FleetTopics(), "hall", "0.1.0");
  CHECK(discovery.birth_topic() == "homeassistant/status");
  CHECK(discovery.action_of("avspeech/kiosk/hall/ha/say") == Action::say);
  CHECK(discovery.action_of("avspeech/kiosk/hall/ha/expression") == Action::expression);
  CHECK_FALSE(discovery.action_of("avspeech/kiosk/hall/ha/word").has_value());  // the kiosk's own, not a command
  CHECK_FALSE(discovery.action_of("avspeech/kiosk/other/ha/say").has_value());
  CHECK(discovery.command_topics().size() == 5);

  CHECK(accepted(Action::say, "Someone is at the door.").speak().text() == "Someone is at the door.");
  CHECK(accepted(Action::stop, "PRESS").has_stop());
  CHECK(accepted(Action::pause, "PRESS").has_pause());
  CHECK(accepted(Action::resume, "PRESS").has_resume());
  CHECK(accepted(Action::expression, "happy").set_expression().emotion() == v1::EMOTION_HAPPY);

  for (const char* empty : {"", "   ", "\n\t"}) {
    const Refusal r = refused(Action::say, empty);
    CHECK(r.command_id == "ha/say");
    CHECK(r.code == v1::ERROR_INVALID_ARGUMENT);
  }
  fleet::CommandLimits limits;
  limits.max_command_bytes = 100;
  const Refusal huge = refused(Action::say, std::string(101, 'a'), limits);
  CHECK(huge.code == v1::ERROR_TOO_LARGE);
  CHECK(huge.message.find("101 bytes") != std::string::npos);
  CHECK(accepted(Action::say, std::string(100, 'a')).speak().text().size() == 100);
  CHECK(refused(Action::say, "caf\xC3").message.find("UTF-8") != std::string::npos);
  CHECK(refused(Action::expression, "joyful").message.find("neutral, happy") != std::string::npos);
  CHECK(refused(Action::expression, "HAPPY").command_id == "ha/expression");
  CHECK(refused(Action::stop, "press").command_id == "ha/stop");
  CHECK(refused(Action::pause, "").code == v1::ERROR_INVALID_ARGUMENT);
}
