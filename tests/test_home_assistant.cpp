// Home Assistant's MQTT discovery through a real Mosquitto broker, with real kiosks
// (avspeechd on the virtual sink, --mqtt-ha-discovery) and a client that does what Home
// Assistant does: it reads the retained discovery configs, checks each against a schema
// written from HA's documented fields (tests/data/home_assistant_discovery.schema.json),
// renders their Jinja2 templates against the kiosk's real status payloads
// (tests/scripts/home_assistant_check.py, Debian's python3-jsonschema and python3-jinja2)
// and publishes on the command topics as HA does: plain text to notify, PRESS to a button,
// an option to the select. The kiosk speaks, stops, pauses and changes its face; its
// entities go unavailable through its last will (kill -9) and come back when it restarts
// or when HA announces itself on its birth topic.
// ctest-labels: fleet
// ctest-link: avspeech_mqtt;nlohmann_json::nlohmann_json
#include <catch2/catch.hpp>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "avspeech/v1/fleet.pb.h"
#include "common/mqtt/fleet_topics.hpp"
#include "common/mqtt/message_queue.hpp"
#include "common/proto_json.hpp"
#include "tests/support/mosquitto_broker.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using nlohmann::json;
using test::MosquittoBroker;
using test::ServerProcess;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::size_t kEntities = 7;  // notify, two sensors, select, three buttons
const std::string kPython = "/usr/bin/python3";  // Debian's, with its python3-jsonschema and python3-jinja2

std::vector<std::string> hall_arguments(const MosquittoBroker& broker, std::vector<std::string> extra = {"--mqtt-ha-discovery"}) {
  return test::kiosk_arguments(broker, "hall", {}, std::move(extra));
}

void require_python_modules() {
  if (test::run_command(kPython + " -c 'import jsonschema, jinja2' 2>&1").status != 0)
    test::skip_test("/usr/bin/python3 lacks jsonschema or jinja2 (deploy/install-deps.sh installs python3-jsonschema "
                    "and python3-jinja2)");
}

// The text of a file for the check script's standard input, removed when it goes.
class TempFile {
 public:
  explicit TempFile(const std::string& text) {
    static int count = 0;
    path_ = "/tmp/avspeech-ha-" + std::to_string(getpid()) + "-" + std::to_string(++count) + ".json";
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string check_script() { return kPython + " " + AVSPEECH_TEST_SCRIPTS_DIR "/home_assistant_check.py"; }

// Validates discovery configs (topic -> payload) against HA's documented schema.
test::CommandResult validate(const std::map<std::string, std::string>& configs, const std::string& prefix = "homeassistant") {
  const TempFile input(json(configs).dump());
  return test::run_command(check_script() + " validate " AVSPEECH_SOURCE_DIR "/tests/data/home_assistant_discovery.schema.json " +
                           prefix + " < " + input.path() + " 2>&1");
}

// Renders `template_text` as HA renders an MQTT template, once for each payload.
std::vector<std::string> render(const std::string& template_text, const std::vector<std::string>& payloads) {
  json items = json::array();
  for (const auto& p : payloads) items.push_back({{"template", template_text}, {"payload", p}});
  const TempFile input(items.dump());
  const auto r = test::run_command(check_script() + " render < " + input.path() + " 2>&1");
  INFO(r.out);
  REQUIRE(r.status == 0);
  std::vector<std::string> out;
  for (const auto& result : json::parse(r.out)) {
    INFO(template_text << " -> " << result.dump());
    REQUIRE(result.is_string());  // not {"error": ...}
    out.push_back(result.get<std::string>());
  }
  return out;
}
std::string render(const std::string& template_text, const std::string& payload) { return render(template_text, std::vector{payload})[0]; }

// Home Assistant's side of the broker: the discovery configs, the kiosk's status, events
// and words, and HA's own publishes.
class HomeAssistant {
 public:
  explicit HomeAssistant(const MosquittoBroker& broker, std::string prefix = "homeassistant", std::string username = "",
                         std::string password = "")
      : prefix_(std::move(prefix)), connection_(library_, options(broker, std::move(username), std::move(password)), queue_) {
    connection_.start();
    REQUIRE(connection_.wait_connected(std::chrono::seconds(5)));
    for (const auto& pattern : {prefix_ + "/#", topics.all_statuses(), topics.all_events(), topics.home_assistant("+", "word")})
      REQUIRE(connection_.subscribe(pattern, 1));
  }

  void publish(const std::string& topic, const std::string& payload, bool retain = false) {
    int id = 0;
    REQUIRE(connection_.publish(topic, payload, 1, retain, &id));
    REQUIRE(connection_.wait_published(id, std::chrono::seconds(5)));
  }

  // Takes in what arrives until `condition` holds.
  void wait_for(const std::function<bool()>& condition, std::chrono::milliseconds limit = std::chrono::seconds(15)) {
    const auto deadline = Clock::now() + limit;
    while (!condition())
      if (!pump(deadline)) FAIL("not seen in time");
  }
  void drain(std::chrono::milliseconds span) {
    const auto deadline = Clock::now() + span;
    while (pump(deadline)) {
    }
  }

  // The hall kiosk's newest status, parsed.
  v1::KioskStatus status() const {
    v1::KioskStatus s;
    if (!statuses.empty()) REQUIRE_FALSE(parse_json_message(statuses.back(), s).has_value());
    return s;
  }
  bool online() const { return !statuses.empty() && status().online(); }
  bool offline() const { return !statuses.empty() && !status().online(); }
  v1::PlaybackState state() const { return status().status().state(); }

  const v1::FleetEvent* event_where(const std::function<bool(const v1::FleetEvent&)>& predicate) const {
    for (const auto& e : events)
      if (predicate(e)) return &e;
    return nullptr;
  }
  v1::FleetEvent wait_for_event(const std::function<bool(const v1::FleetEvent&)>& predicate) {
    wait_for([&] { return event_where(predicate) != nullptr; });
    return *event_where(predicate);
  }

  json config(const std::string& component, const std::string& object) const {
    return json::parse(configs.at(prefix_ + "/" + component + "/hall/" + object + "/config"));
  }

  mqtt::FleetTopics topics;
  std::map<std::string, std::string> configs;  // the latest payload on each discovery topic
  std::size_t config_messages = 0;             // how many have arrived, repeats included
  bool every_config_retained = true;
  std::vector<std::string> statuses;           // the hall kiosk's, as published
  std::vector<v1::FleetEvent> events;
  std::vector<std::string> words;

 private:
  static mqtt::ConnectionOptions options(const MosquittoBroker& broker, std::string username, std::string password) {
    mqtt::ConnectionOptions o;
    o.broker = mqtt::parse_broker_url(broker.url());
    static int connections = 0;  // one client id each: the broker drops a connection whose id another takes
    o.client_id = "home-assistant-" + std::to_string(getpid()) + "-" + std::to_string(++connections);
    o.username = std::move(username);
    o.password = std::move(password);
    return o;
  }

  bool pump(Clock::time_point deadline) {
    const auto m = queue_.next(deadline);
    if (!m) return false;
    if (m->topic.ends_with("/config")) {
      configs[m->topic] = m->payload;
      ++config_messages;
      every_config_retained &= m->retain;
    } else if (m->topic == topics.status("hall")) {
      statuses.push_back(m->payload);
    } else if (m->topic == topics.events("hall")) {
      v1::FleetEvent e;
      REQUIRE_FALSE(parse_json_message(m->payload, e).has_value());
      events.push_back(e);
    } else if (m->topic == topics.home_assistant("hall", "word")) {
      words.push_back(m->payload);
    }
    return true;
  }

  std::string prefix_;
  mqtt::MosquittoLibrary library_;
  mqtt::MessageQueue queue_;
  mqtt::Connection connection_;
};

bool is_kind(const v1::FleetEvent& e, v1::UtteranceEvent::Kind kind, UtteranceId utterance) {
  return e.has_utterance_event() && e.utterance_event().kind() == kind && e.utterance_event().utterance() == utterance;
}

// Speaks `text` as HA's notify does and returns the utterance, once it is heard.
UtteranceId say(HomeAssistant& ha, const std::string& text) {
  ha.events.clear();
  ha.publish(ha.topics.home_assistant("hall", "say"), text);
  const auto accepted = ha.wait_for_event([](const v1::FleetEvent& e) { return e.command_id() == "ha/say" && e.has_result(); });
  const UtteranceId utterance = accepted.result().speak().utterance();
  REQUIRE(utterance > 0);
  ha.wait_for_event([&](const v1::FleetEvent& e) { return is_kind(e, v1::UtteranceEvent::STARTED, utterance); });
  return utterance;
}

// Presses the button `button` as HA does and waits for the kiosk's answer.
void press(HomeAssistant& ha, const std::string& button) {
  ha.events.clear();
  ha.publish(ha.topics.home_assistant("hall", button), "PRESS");
  ha.wait_for_event([&](const v1::FleetEvent& e) { return e.command_id() == "ha/" + button && e.result().has_done(); });
}

const std::string kLongText =
    "This announcement is long enough to be stopped, paused and resumed while it is still being spoken, "
    "sentence after sentence, by the kiosk in the hall.";

}  // namespace

TEST_CASE("discovery: retained configs valid against HA's schema, again at a restart and at HA's birth; "
          "availability follows the kiosk's life") {
  require_python_modules();
  MosquittoBroker broker;
  auto kiosk = std::make_unique<ServerProcess>(hall_arguments(broker));
  REQUIRE(test::wait_until([&] { return kiosk->log().find("published 7 of 7 Home Assistant") != std::string::npos; },
                           std::chrono::seconds(10)));
  // Home Assistant connects later: what it reads is what the broker retained.
  HomeAssistant ha(broker);
  ha.wait_for([&] { return ha.configs.size() == kEntities && ha.online(); });
  CHECK(ha.every_config_retained);

  const auto valid = validate(ha.configs);
  INFO(valid.out);
  CHECK(valid.status == 0);
  CHECK(test::lines_with(valid.out, "valid homeassistant/").size() == kEntities);
  {
    // The schema can fail: a select without its options, a misspelt key, a node id HA refuses.
    std::map<std::string, std::string> broken = ha.configs;
    json select = ha.config("select", "expression");
    select.erase("options");
    broken["homeassistant/select/hall/expression/config"] = select.dump();
    json stop = ha.config("button", "stop");
    stop["comand_topic"] = stop["command_topic"];
    broken["homeassistant/button/hall/stop/config"] = stop.dump();
    broken["homeassistant/button/hall.2/stop/config"] = ha.config("button", "stop").dump();
    const auto invalid = validate(broken);
    INFO(invalid.out);
    CHECK(invalid.status == 1);
    CHECK(test::lines_with(invalid.out, "invalid ").size() == 3);
  }

  // The templates, as HA renders them, on the kiosk's real retained status.
  const std::string availability = ha.config("notify", "say").at("availability")[0].at("value_template");
  const std::string state = ha.config("sensor", "state").at("value_template");
  const std::string expression = ha.config("select", "expression").at("value_template");
  for (const auto& [component, object] : std::vector<std::pair<std::string, std::string>>{
           {"notify", "say"}, {"sensor", "state"}, {"sensor", "word"}, {"select", "expression"}, {"button", "stop"}}) {
    INFO(object);
    CHECK(ha.config(component, object).at("availability")[0].at("value_template") == availability);
  }
  CHECK(render(availability, ha.statuses.back()) == "online");
  CHECK(render(state, ha.statuses.back()) == "idle");
  CHECK(render(expression, ha.statuses.back()) == "neutral");

  SECTION("kill -9: the last will makes every entity unavailable; a restart brings them back, configs and all") {
    kill(kiosk->pid(), SIGKILL);
    ha.wait_for([&] { return ha.offline(); });
    CHECK(render(availability, ha.statuses.back()) == "offline");
    CHECK(render(state, ha.statuses.back()) == "idle");  // the last will has no status: no template error
    CHECK(render(expression, ha.statuses.back()) == "neutral");
    const std::size_t before = ha.config_messages;
    kiosk = std::make_unique<ServerProcess>(hall_arguments(broker));
    ha.wait_for([&] { return ha.config_messages >= before + kEntities && ha.online(); });
    CHECK(render(availability, ha.statuses.back()) == "online");
    CHECK(validate(ha.configs).status == 0);
  }
  SECTION("HA's birth message: the configs go out again; its last will (\"offline\") changes nothing") {
    const std::size_t before = ha.config_messages;
    ha.publish("homeassistant/status", "online");
    ha.wait_for([&] { return ha.config_messages >= before + kEntities; });
    CHECK(ha.config_messages == before + kEntities);
    CHECK(kiosk->log().find("Home Assistant is online") != std::string::npos);
    ha.publish("homeassistant/status", "offline");
    ha.drain(std::chrono::milliseconds(500));
    CHECK(ha.config_messages == before + kEntities);
  }
  SECTION("a clean stop: the kiosk's own offline status, the same for HA") {
    CHECK(kiosk->terminate() == 0);
    ha.wait_for([&] { return ha.offline(); });
    CHECK(render(availability, ha.statuses.back()) == "offline");
  }
}

TEST_CASE("HA's commands: notify speaks, the sensors show the state and the words, the buttons stop, pause and "
          "resume, the select changes the face") {
  require_python_modules();
  MosquittoBroker broker;
  ServerProcess kiosk(hall_arguments(broker));
  HomeAssistant ha(broker);
  ha.wait_for([&] { return ha.configs.size() == kEntities && ha.online(); });
  const std::string state = ha.config("sensor", "state").at("value_template");

  SECTION("notify: the message is spoken; the state reads idle, speaking, idle; the word sensor follows") {
    const std::size_t first = ha.statuses.size() - 1;
    const UtteranceId utterance = say(ha, "Someone is at the front door.");
    ha.wait_for_event([&](const v1::FleetEvent& e) { return is_kind(e, v1::UtteranceEvent::FINISHED, utterance); });
    ha.wait_for([&] { return ha.state() == v1::PLAYBACK_STOPPED && !ha.words.empty() && ha.words.back().empty(); });
    const auto states = render(state, std::vector(ha.statuses.begin() + static_cast<std::ptrdiff_t>(first), ha.statuses.end()));
    std::string seen;
    for (const auto& s : states)
      if (seen.empty() || !seen.ends_with(s)) seen += (seen.empty() ? "" : " ") + s;
    CHECK(seen == "idle speaking idle");
    // Each word as it is heard, then nothing once the utterance is over.
    INFO(json(ha.words).dump());
    CHECK(std::find(ha.words.begin(), ha.words.end(), "Someone") != ha.words.end());
    CHECK(std::find(ha.words.begin(), ha.words.end(), "door") != ha.words.end());
    CHECK(ha.words.back().empty());
  }
  SECTION("stop: the utterance is cancelled") {
    const UtteranceId utterance = say(ha, kLongText);
    press(ha, "stop");
    ha.wait_for_event([&](const v1::FleetEvent& e) { return is_kind(e, v1::UtteranceEvent::CANCELLED, utterance); });
    ha.wait_for([&] { return ha.state() == v1::PLAYBACK_STOPPED; });
    CHECK(render(state, ha.statuses.back()) == "idle");
    ha.wait_for([&] { return !ha.words.empty() && ha.words.back().empty(); });  // the word sensor clears
  }
  SECTION("pause and resume: paused, then speaking again") {
    const UtteranceId utterance = say(ha, kLongText);
    press(ha, "pause");
    ha.wait_for([&] { return ha.state() == v1::PLAYBACK_PAUSED; });
    CHECK(render(state, ha.statuses.back()) == "paused");
    press(ha, "resume");
    ha.wait_for([&] { return ha.state() == v1::PLAYBACK_PLAYING; });
    CHECK(render(state, ha.statuses.back()) == "speaking");
    press(ha, "stop");
    ha.wait_for_event([&](const v1::FleetEvent& e) { return is_kind(e, v1::UtteranceEvent::CANCELLED, utterance); });
  }
  SECTION("the select: the face's expression changes, and the select reads it back") {
    const std::string expression = ha.config("select", "expression").at("value_template");
    ha.events.clear();
    ha.publish(ha.topics.home_assistant("hall", "expression"), "surprised");
    ha.wait_for_event([](const v1::FleetEvent& e) { return e.command_id() == "ha/expression" && e.result().has_done(); });
    ha.wait_for([&] { return ha.status().status().expression().emotion() == v1::EMOTION_SURPRISED; });
    CHECK(ha.status().status().expression().intensity_percent() == 100);
    CHECK(render(expression, ha.statuses.back()) == "surprised");
  }
}

TEST_CASE("bad payloads on HA's topics: an error event each, and the kiosk carries on") {
  MosquittoBroker broker;
  HomeAssistant ha(broker);
  // A retained command would run again at every reconnect: refused when the kiosk
  // subscribes. (Published while the kiosk listens, the broker would hand it on as a plain
  // message: MQTT 3.1.1 clears the flag for established subscriptions.)
  const std::string say_topic = ha.topics.home_assistant("hall", "say");
  ha.publish(say_topic, "Stale.", true);
  ServerProcess kiosk(hall_arguments(broker));
  const auto stale = ha.wait_for_event([](const v1::FleetEvent& x) { return x.command_id() == "ha/say"; });
  REQUIRE(stale.has_error());
  CHECK(stale.error().message().find("retained") != std::string::npos);
  ha.publish(say_topic, "", true);  // clears it (and reaches the kiosk as an empty message)
  ha.wait_for([&] { return ha.online(); });

  const auto error_for = [&](const std::string& leaf, const std::string& payload) {
    INFO(leaf << " " << payload.substr(0, 40));
    ha.drain(std::chrono::milliseconds(200));
    ha.events.clear();
    ha.publish(ha.topics.home_assistant("hall", leaf), payload);
    const auto e = ha.wait_for_event([&](const v1::FleetEvent& x) { return x.command_id() == "ha/" + leaf; });
    REQUIRE(e.has_error());
    return e.error();
  };
  CHECK(error_for("say", "").code() == v1::ERROR_INVALID_ARGUMENT);
  CHECK(error_for("say", " \n ").message().find("nothing to say") != std::string::npos);
  CHECK(error_for("expression", "joyful").message().find("unknown expression") != std::string::npos);
  CHECK(error_for("stop", "press").code() == v1::ERROR_INVALID_ARGUMENT);
  // Over the 2 MiB a command may have: refused before anything is parsed.
  CHECK(error_for("say", std::string((2 << 20) + 1, 'a')).code() == v1::ERROR_TOO_LARGE);
  // Under it, but over the text the service takes (max-text-kb, 1 MiB): the service refuses it.
  const auto too_long = error_for("say", std::string(1100 * 1024, 'a'));
  CHECK(too_long.code() == v1::ERROR_INVALID_ARGUMENT);
  CHECK(too_long.message().find("text is 1126400 bytes") != std::string::npos);

  const UtteranceId utterance = say(ha, "Still here.");
  ha.wait_for_event([&](const v1::FleetEvent& e) { return is_kind(e, v1::UtteranceEvent::FINISHED, utterance); });
  CHECK(kill(kiosk.pid(), 0) == 0);
}

TEST_CASE("without mqtt-ha-discovery: no configs, and HA's topics are not listened to") {
  MosquittoBroker broker;
  ServerProcess kiosk(hall_arguments(broker, {}));
  HomeAssistant ha(broker);
  ha.wait_for([&] { return ha.online(); });
  ha.publish(ha.topics.home_assistant("hall", "say"), "Not heard.");
  ha.publish("homeassistant/status", "online");
  ha.drain(std::chrono::seconds(1));
  CHECK(ha.configs.empty());
  CHECK(ha.events.empty());
  CHECK(kiosk.log().find("Home Assistant") == std::string::npos);
}

TEST_CASE("mqtt-ha-discovery switched off: the configs a run with it left retained are removed") {
  MosquittoBroker broker;
  {
    ServerProcess with(hall_arguments(broker));
    REQUIRE(test::wait_until([&] { return with.log().find("published 7 of 7 Home Assistant") != std::string::npos; },
                             std::chrono::seconds(10)));
  }
  {
    HomeAssistant before(broker);
    before.wait_for([&] { return before.configs.size() == kEntities; });  // retained, with the kiosk gone
  }
  ServerProcess without(hall_arguments(broker, {}));
  REQUIRE(test::wait_until(
      [&] { return test::lines_with(without.log(), "removed the Home Assistant discovery config").size() == kEntities; },
      std::chrono::seconds(10)));
  // A Home Assistant connected meanwhile saw each config retained and then removed (an empty
  // config: it removes the entity), or none at all if the removals came first; one
  // connecting after that finds none retained.
  {
    HomeAssistant ha(broker);
    ha.wait_for([&] { return ha.online(); });
    ha.drain(std::chrono::seconds(1));
    for (const auto& [topic, payload] : ha.configs) {
      INFO(topic);
      CHECK(payload.empty());
    }
  }
  HomeAssistant ha(broker);
  ha.wait_for([&] { return ha.online(); });
  ha.drain(std::chrono::seconds(1));
  CHECK(ha.configs.empty());
  // and a kiosk that never had them removes nothing, and says nothing of Home Assistant
  ServerProcess other(test::kiosk_arguments(broker, "lobby", {}, {}));
  ha.drain(std::chrono::seconds(2));
  CHECK(other.log().find("Home Assistant") == std::string::npos);
}

TEST_CASE("the options in the config file, and in --help") {
  require_python_modules();
  MosquittoBroker broker;
  const std::string config = "/tmp/avspeech-ha-" + std::to_string(getpid()) + ".conf";
  std::ofstream(config) << "mqtt-ha-discovery = true\nmqtt-ha-discovery-prefix = site/ha\n";
  ServerProcess kiosk(hall_arguments(broker, {"--config", config}));
  HomeAssistant ha(broker, "site/ha");
  ha.wait_for([&] { return ha.configs.size() == kEntities; });
  for (const auto& [topic, payload] : ha.configs) CHECK(topic.starts_with("site/ha/"));
  CHECK(validate(ha.configs, "site/ha").status == 0);
  const std::size_t before = ha.config_messages;
  ha.publish("site/ha/status", "online");  // the birth topic moves with the prefix
  ha.wait_for([&] { return ha.config_messages >= before + kEntities; });
  std::remove(config.c_str());

  const auto help = test::run_command(test::daemon_path() + " --help 2>&1");
  CHECK(help.out.find("--mqtt-ha-discovery ") != std::string::npos);
  CHECK(help.out.find("--mqtt-ha-discovery-prefix") != std::string::npos);
  const auto bad = test::run_daemon_briefly("--mqtt-broker " + broker.url() + " --mqtt-ha-discovery-prefix 'ha/#'");
  CHECK(bad.status == 2);
  CHECK(bad.out.find("mqtt-ha-discovery-prefix") != std::string::npos);
}

TEST_CASE("the shipped ACL: Home Assistant's user discovers and commands the kiosk; another kiosk cannot forge its configs") {
  if (test::run_command("command -v mosquitto_passwd >/dev/null 2>&1").status != 0)
    test::skip_test("mosquitto_passwd is not installed (deploy/install-deps.sh installs mosquitto)");
  const test::PasswordFile passwords({{"hall", "hall-secret"}, {"cellar", "cellar-secret"}, {"homeassistant", "ha-secret"}});
  MosquittoBroker broker(MosquittoBroker::Access{passwords.path(), AVSPEECH_SOURCE_DIR "/deploy/mosquitto/avspeech-fleet.acl"});
  ServerProcess kiosk(hall_arguments(
      broker, {"--mqtt-ha-discovery", "--mqtt-username", "hall", "--mqtt-password-file", passwords.secret("hall", "hall-secret")}));
  HomeAssistant ha(broker, "homeassistant", "homeassistant", "ha-secret");
  ha.wait_for([&] { return ha.configs.size() == kEntities && ha.online(); });
  const std::string say_config = ha.configs.at("homeassistant/notify/hall/say/config");

  // A kiosk's user, but not this kiosk's: its writes to hall's configs are dropped.
  {
    HomeAssistant cellar(broker, "homeassistant", "cellar", "cellar-secret");
    cellar.publish("homeassistant/notify/hall/say/config", R"({"command_topic":"elsewhere"})", true);
  }
  ha.drain(std::chrono::milliseconds(500));
  CHECK(ha.configs.at("homeassistant/notify/hall/say/config") == say_config);
  // Home Assistant's own writes go through: its birth message, then the notify's message.
  const std::size_t before = ha.config_messages;
  ha.publish("homeassistant/status", "online");
  ha.wait_for([&] { return ha.config_messages >= before + kEntities; });
  ha.publish(ha.topics.home_assistant("hall", "say"), "Come in.");
  ha.wait_for([&] { return ha.state() == v1::PLAYBACK_PLAYING; });
  ha.wait_for([&] { return !ha.words.empty(); });  // the word topic: written by the kiosk, read by HA
  CHECK(ha.events.empty());                        // not Home Assistant's to read
}
