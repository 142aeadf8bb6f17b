#include "server/fleet/home_assistant_discovery.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "common/log.hpp"
#include "common/utf8.hpp"
#include "common/ascii.hpp"

namespace avspeech::fleet::home_assistant {

using nlohmann::json;

namespace {

// The kiosk's command topics' last level, which is also the entity's object id.
struct ActionTopic {
  Action action;
  std::string_view leaf;
};
constexpr ActionTopic kActionTopics[] = {
    {Action::say, "say"},       {Action::stop, "stop"},   {Action::pause, "pause"},
    {Action::resume, "resume"}, {Action::expression, "expression"},
};

std::string_view leaf(Action action) {
  return std::find_if(std::begin(kActionTopics), std::end(kActionTopics),
                      [&](const ActionTopic& t) { return t.action == action; })
      ->leaf;
}

struct Button {
  Action action;
  std::string_view name, icon;
};
constexpr Button kButtons[] = {
    {Action::stop, "Stop", "mdi:stop"},
    {Action::pause, "Pause", "mdi:pause"},
    {Action::resume, "Resume", "mdi:play"},
};

// What the state sensor shows for each playback state: a stalled sink is still speaking,
// as far as anyone near the kiosk can tell.
struct StateName {
  v1::PlaybackState state;
  std::string_view name;
};
constexpr StateName kStateNames[] = {
    {v1::PLAYBACK_STOPPED, "idle"},
    {v1::PLAYBACK_PLAYING, "speaking"},
    {v1::PLAYBACK_STALLED, "speaking"},
    {v1::PLAYBACK_PAUSED, "paused"},
};

constexpr std::string_view kEmotionPrefix = "EMOTION_";


bool fits_discovery_topic(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

// FNV-1a, 32 bits: the same name gives the same node id in every build and version.
std::uint32_t stable_hash(std::string_view text) {
  std::uint32_t h = 2166136261u;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 16777619u;
  }
  return h;
}

// The templates read the kiosk's retained status (KioskStatus in protobuf's JSON mapping,
// every field written): {"online":true,"status":{"state":"PLAYBACK_PLAYING",
// "expression":{"emotion":"EMOTION_HAPPY",...},...},...}. The last will has no "status", so
// each step is guarded: a template that fails leaves HA with an error in its log.
constexpr std::string_view kAvailabilityTemplate =
    "{{ 'online' if value_json is defined and value_json.online else 'offline' }}";

std::string state_template() {
  std::string table;
  for (const auto& [state, name] : kStateNames)
    table += (table.empty() ? "'" : ", '") + v1::PlaybackState_Name(state) + "': '" + std::string(name) + "'";
  return "{% set state = value_json.status.state if value_json.status is defined and value_json.status.state is "
         "defined else '' %}{{ {" +
         table + "}.get(state, '" + std::string(kStateNames[0].name) + "') }}";
}

std::string expression_template() {
  return "{% set emotion = value_json.status.expression.emotion if value_json.status is defined and "
         "value_json.status.expression is defined and value_json.status.expression.emotion is defined else '" +
         v1::Emotion_Name(v1::EMOTION_NEUTRAL) + "' %}{{ emotion | replace('" + std::string(kEmotionPrefix) +
         "', '') | lower }}";
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

std::string node_id(std::string_view kiosk) {
  std::string node;
  bool changed = false;
  for (const char c : kiosk) {
    changed |= !fits_discovery_topic(c);
    node += fits_discovery_topic(c) ? c : '_';
  }
  if (!changed && !node.empty()) return node;
  char hash[16];
  std::snprintf(hash, sizeof hash, "_%08x", static_cast<unsigned>(stable_hash(kiosk)));
  return node + hash;
}

namespace {

struct ExpressionOption {
  std::string option;
  v1::Emotion emotion;
};

// From the protocol's own list, so that an emotion added there is offered here too.
std::vector<ExpressionOption> expressions() {
  std::vector<ExpressionOption> out;
  const auto* emotions = v1::Emotion_descriptor();
  for (int i = 0; i < emotions->value_count(); ++i) {
    std::string_view name = emotions->value(i)->name();
    if (name.starts_with(kEmotionPrefix)) name.remove_prefix(kEmotionPrefix.size());
    out.push_back({ascii_lowercase(name), static_cast<v1::Emotion>(emotions->value(i)->number())});
  }
  return out;
}

}  // namespace

std::vector<std::string> expression_options() {
  std::vector<std::string> options;
  for (auto& e : expressions()) options.push_back(std::move(e.option));
  return options;
}

std::vector<std::string> state_options() {
  std::vector<std::string> options;
  for (const auto& s : kStateNames)
    if (std::find(options.begin(), options.end(), s.name) == options.end()) options.emplace_back(s.name);
  return options;
}

Discovery::Discovery(std::string discovery_prefix, const mqtt::FleetTopics& topics, std::string kiosk,
                     std::string version)
    : prefix_(std::move(discovery_prefix)), kiosk_(std::move(kiosk)), version_(std::move(version)),
      node_(node_id(kiosk_)), status_topic_(topics.status(kiosk_)), word_topic_(topics.home_assistant(kiosk_, "word")),
      birth_topic_(prefix_ + "/status") {
  mqtt::check_topic_prefix(prefix_, "the Home Assistant discovery prefix");
  for (const auto& [action, name] : kActionTopics) command_topics_.emplace_back(topics.home_assistant(kiosk_, name), action);
}

const std::string& Discovery::topic_of(Action action) const {
  return std::find_if(command_topics_.begin(), command_topics_.end(), [&](const auto& t) { return t.second == action; })
      ->first;
}

std::optional<Action> Discovery::action_of(std::string_view topic) const {
  for (const auto& [t, action] : command_topics_)
    if (t == topic) return action;
  return std::nullopt;
}

std::vector<Config> Discovery::configs() const {
  // Every config carries the whole device: whichever HA reads first creates it.
  const json device = {{"identifiers", json::array({"avspeech_" + node_})},
                       {"name", kiosk_},
                       {"manufacturer", "avspeech"},
                       {"model", "avspeechd kiosk"},
                       {"sw_version", version_}};
  const json origin = {{"name", "avspeechd"}, {"sw_version", version_}};
  const json availability = json::array({{{"topic", status_topic_},
                                          {"value_template", kAvailabilityTemplate},
                                          {"payload_available", "online"},
                                          {"payload_not_available", "offline"}}});
  std::vector<Config> out;
  const auto add = [&](std::string_view component, std::string_view object_id, std::string_view name, json fields) {
    fields["unique_id"] = "avspeech_" + node_ + "_" + std::string(object_id);
    fields["name"] = std::string(name);
    fields["device"] = device;
    fields["origin"] = origin;
    fields["availability"] = availability;
    fields["qos"] = 1;  // HA subscribes and publishes at least once, as the fleet's topics are
    out.push_back({prefix_ + "/" + std::string(component) + "/" + node_ + "/" + std::string(object_id) + "/config",
                   dump(fields)});
  };
  add("notify", leaf(Action::say), "Say",
      {{"command_topic", topic_of(Action::say)}, {"icon", "mdi:account-voice"}});
  add("sensor", "state", "State",
      {{"state_topic", status_topic_},
       {"value_template", state_template()},
       {"device_class", "enum"},
       {"options", state_options()},
       {"icon", "mdi:account-voice"}});
  add("sensor", "word", "Word", {{"state_topic", word_topic_}, {"icon", "mdi:text"}});
  add("select", leaf(Action::expression), "Expression",
      {{"command_topic", topic_of(Action::expression)},
       {"state_topic", status_topic_},
       {"value_template", expression_template()},
       {"options", expression_options()},
       {"icon", "mdi:emoticon-outline"}});
  for (const auto& button : kButtons)
    add("button", leaf(button.action), button.name,
        {{"command_topic", topic_of(button.action)}, {"payload_press", std::string(kPressPayload)}, {"icon", std::string(button.icon)}});
  return out;
}

std::string command_id(Action action) { return "ha/" + std::string(leaf(action)); }

std::variant<v1::Request, Refusal> request_for(Action action, std::string_view payload, const CommandLimits& limits) {
  const auto refuse = [&](v1::ErrorCode code, std::string message) {
    return Refusal{command_id(action), code, std::move(message)};
  };
  if (payload.size() > limits.max_command_bytes)
    return refuse(v1::ERROR_TOO_LARGE, "command of " + std::to_string(payload.size()) + " bytes; the limit is " +
                                           std::to_string(limits.max_command_bytes));
  v1::Request request;
  switch (action) {
    case Action::say:
      if (payload.find_first_not_of(" \t\r\n") == std::string_view::npos)
        return refuse(v1::ERROR_INVALID_ARGUMENT, "nothing to say: the message is empty");
      if (const auto bad = utf8::first_invalid_byte(payload))
        return refuse(v1::ERROR_INVALID_ARGUMENT, "the message is not valid UTF-8 (byte " + std::to_string(*bad) + ")");
      request.mutable_speak()->set_text(std::string(payload));
      return request;
    case Action::stop:
    case Action::pause:
    case Action::resume:
      if (payload != kPressPayload)
        return refuse(v1::ERROR_INVALID_ARGUMENT, "a button press is \"" + std::string(kPressPayload) + "\", not \"" +
                                                      printable(payload, 40) + "\"");
      if (action == Action::stop) request.mutable_stop();
      if (action == Action::pause) request.mutable_pause();
      if (action == Action::resume) request.mutable_resume();
      return request;
    case Action::expression: {
      const auto known = expressions();
      const auto it = std::find_if(known.begin(), known.end(), [&](const ExpressionOption& e) { return e.option == payload; });
      if (it == known.end()) {
        std::string names;
        for (const auto& e : known) names += (names.empty() ? "" : ", ") + e.option;
        return refuse(v1::ERROR_INVALID_ARGUMENT,
                      "unknown expression \"" + printable(payload, 40) + "\"; one of " + names);
      }
      request.mutable_set_expression()->set_emotion(it->emotion);
      // Full intensity, as `avspeech expression` gives by default: a select has one value.
      request.mutable_set_expression()->set_intensity_percent(100);
      return request;
    }
  }
  return refuse(v1::ERROR_INTERNAL, "unknown Home Assistant action");
}

}  // namespace avspeech::fleet::home_assistant
