// avspeech fleet: commands a fleet of kiosks through their MQTT broker (docs/fleet.md).
// One line from a shell makes one kiosk, a group or every kiosk speak:
//   avspeech fleet --broker mqtt://broker say "The museum closes in ten minutes."
// It reads the kiosks' retained statuses first, so that it knows which kiosks should answer,
// publishes the command with a fresh id, and prints each answer and event as a JSON line.
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include <google/protobuf/util/time_util.h>

#include "avspeech/v1/fleet.pb.h"
#include "client/cli/commands.hpp"
#include "client/cli/local_speech.hpp"
#include "common/mqtt/fleet_topics.hpp"
#include "common/mqtt/message_queue.hpp"
#include "common/proto_json.hpp"
#include "common/secret_file.hpp"

namespace po = boost::program_options;
using google::protobuf::util::TimeUtil;

namespace avspeech::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct FleetCliOptions {
  std::string broker, prefix = "avspeech", kiosk, group;
  std::string username, password_file, ca_file, cert_file, key_file;
  int timeout_ms = 5000;
  int start_in_ms = -1, not_after_ms = 0;
  bool wait = false, words = false;
};

std::string env_or(const char* name, const char* fallback) {
  const char* value = std::getenv(name);
  return value && *value ? value : fallback;
}

void add_fleet_cli_options(po::options_description& d, FleetCliOptions& o) {
  d.add_options()
      ("broker", po::value(&o.broker)->default_value(env_or("AVSPEECH_MQTT_BROKER", "mqtt://127.0.0.1:1883")),
       "the fleet's broker, mqtt://HOST[:PORT] or mqtts://HOST[:PORT] (or $AVSPEECH_MQTT_BROKER)")
      ("topic-prefix", po::value(&o.prefix)->default_value(o.prefix), "the kiosks' mqtt-topic-prefix")
      ("kiosk", po::value(&o.kiosk), "command this kiosk only")
      ("group", po::value(&o.group), "command the kiosks of this group (neither: every kiosk)")
      ("username", po::value(&o.username)->default_value(env_or("AVSPEECH_MQTT_USERNAME", ""), ""),
       "user name at the broker (or $AVSPEECH_MQTT_USERNAME)")
      ("password-file", po::value(&o.password_file)->default_value(env_or("AVSPEECH_MQTT_PASSWORD_FILE", ""), ""),
       "read the broker password from this file (or $AVSPEECH_MQTT_PASSWORD_FILE); never on the command line")
      ("ca-file", po::value(&o.ca_file), "mqtts: the CA that signs the broker's certificate")
      ("cert-file", po::value(&o.cert_file), "mqtts: a client certificate")
      ("key-file", po::value(&o.key_file), "mqtts: the client certificate's key")
      ("timeout-ms", po::value(&o.timeout_ms)->default_value(o.timeout_ms), "how long to wait for the kiosks' answers")
      ("start-in-ms", po::value(&o.start_in_ms), "say/calibrate: start this long from now, on every kiosk at once "
       "(by their NTP-synchronised clocks)")
      ("not-after-ms", po::value(&o.not_after_ms)->default_value(0), "kiosks drop the command if it reaches them later "
       "than this after now (0: never)")
      ("words", po::bool_switch(&o.words), "say: also print an event for every word heard")
      ("wait", po::bool_switch(&o.wait), "say/calibrate: wait until every kiosk has finished speaking");
}

std::string read_password(const std::string& path) { return path.empty() ? "" : read_secret_file(path, "the password file"); }

std::string fresh_id() {
  std::random_device random;
  std::ostringstream id;
  id << "cli-" << std::hex << random() << random();
  return id.str();
}

class FleetClient {
 public:
  explicit FleetClient(const FleetCliOptions& o)
      : options_(o), topics_(o.prefix), connection_(library_, connection_options(o), inbox_) {
    connection_.start();
    if (!connection_.wait_connected(std::chrono::milliseconds(o.timeout_ms))) {
      const std::string why = connection_.last_failure();
      throw std::runtime_error("cannot connect to the broker " + o.broker + (why.empty() ? "" : ": " + why));
    }
  }

  // The kiosks' retained statuses, by kiosk name.
  std::map<std::string, v1::KioskStatus> statuses() {
    connection_.subscribe(topics_.all_statuses(), 1);
    // The broker sends the retained statuses as it takes the subscription; a message to a
    // topic of our own, subscribed after it, comes back after them.
    const std::string marker = topics_.prefix() + "/cli/" + fresh_id();
    connection_.subscribe(marker, 1);
    connection_.publish(marker, "", 1, false);
    std::map<std::string, v1::KioskStatus> found;
    const auto deadline = Clock::now() + std::chrono::milliseconds(options_.timeout_ms);
    while (auto m = inbox_.next(deadline)) {
      if (m->topic == marker) break;
      v1::KioskStatus s;
      if (!m->payload.empty() && !parse_json_message(m->payload, s)) found[s.kiosk()] = s;
    }
    return found;
  }

  // The kiosks the command goes to, according to their statuses.
  std::set<std::string> targets(const std::map<std::string, v1::KioskStatus>& statuses) const {
    std::set<std::string> kiosks;
    for (const auto& [name, s] : statuses) {
      if (!s.online()) continue;
      const bool in_group = std::find(s.groups().begin(), s.groups().end(), options_.group) != s.groups().end();
      if ((!options_.kiosk.empty() && name == options_.kiosk) || (!options_.group.empty() && in_group) ||
          (options_.kiosk.empty() && options_.group.empty()))
        kiosks.insert(name);
    }
    return kiosks;
  }

  // Publishes `command` and prints the answers and events that belong to it, until every
  // kiosk in `expected` is done. Returns the exit status.
  int run(v1::FleetCommand command, std::set<std::string> expected, bool until_heard) {
    connection_.subscribe(topics_.all_events(), 1);
    const std::string topic = !options_.kiosk.empty()   ? topics_.kiosk_command(options_.kiosk)
                              : !options_.group.empty() ? topics_.group_command(options_.group)
                                                        : topics_.fleet_command();
    int id = 0;
    if (!connection_.publish(topic, to_json_text(command), 1, false, &id) ||
        !connection_.wait_published(id, std::chrono::milliseconds(options_.timeout_ms)))
      throw std::runtime_error("the broker did not take the command");
    if (expected.empty()) {
      std::cerr << "avspeech fleet: published on " << topic << ", but no kiosk there is online\n";
      return 1;
    }
    int status = 0;
    const auto wait = until_heard ? std::chrono::hours(24) : std::chrono::milliseconds(options_.timeout_ms);
    const auto deadline = Clock::now() + wait;
    while (!expected.empty()) {
      const auto m = inbox_.next(deadline);
      if (!m) {
        std::string missing;
        for (const auto& k : expected) missing += " " + k;
        std::cerr << "avspeech fleet: no answer from" << missing << "\n";
        return 1;
      }
      v1::FleetEvent e;
      if (parse_json_message(m->payload, e) || e.command_id() != command.id()) continue;
      std::cout << to_json_text(e) << std::endl;
      const bool failed = e.has_error() || (e.has_utterance_event() &&
                                            (e.utterance_event().kind() == v1::UtteranceEvent::CANCELLED ||
                                             e.utterance_event().kind() == v1::UtteranceEvent::FAILED));
      const bool ended = e.has_utterance_event() && (e.utterance_event().kind() == v1::UtteranceEvent::FINISHED ||
                                                     e.utterance_event().kind() == v1::UtteranceEvent::CANCELLED ||
                                                     e.utterance_event().kind() == v1::UtteranceEvent::FAILED);
      if (failed) status = 1;
      if (failed || ended || (e.has_result() && !until_heard)) expected.erase(e.kiosk());
    }
    return status;
  }

 private:
  static mqtt::ConnectionOptions connection_options(const FleetCliOptions& o) {
    mqtt::ConnectionOptions c;
    c.broker = mqtt::parse_broker_url(o.broker);
    c.username = o.username;
    c.password = read_password(o.password_file);
    c.ca_file = o.ca_file;
    c.cert_file = o.cert_file;
    c.key_file = o.key_file;
    return c;
  }

  FleetCliOptions options_;
  mqtt::FleetTopics topics_;
  mqtt::MosquittoLibrary library_;
  mqtt::MessageQueue inbox_;
  mqtt::Connection connection_;
};

google::protobuf::Timestamp wall_clock_in(int ms) {
  const auto t = std::chrono::system_clock::now() + std::chrono::milliseconds(ms);
  return TimeUtil::NanosecondsToTimestamp(std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
}

}  // namespace

int fleet_command(const std::vector<std::string>& args) {
  FleetCliOptions o;
  std::string action, argument, voice;
  po::options_description options("fleet options");
  add_fleet_cli_options(options, o);
  options.add_options()
      ("action", po::value(&action)->required(), "say, stop, pause, resume, expression, calibrate, status or send")
      ("argument", po::value(&argument), "say: the text; expression: the emotion; send: a FleetCommand or Request "
       "in JSON")
      ("voice", po::value(&voice), "say: voice name, identifier or language code");
  po::positional_options_description positional;
  positional.add("action", 1).add("argument", 1);
  int status = 0;
  if (!parse_command_line(args,
                          "usage: avspeech fleet [--kiosk K | --group G] ACTION [ARGUMENT] [options]\n"
                          "  say TEXT | stop | pause | resume | expression EMOTION | calibrate | status | send JSON",
                          options, positional, status))
    return status;
  if (!o.kiosk.empty() && !o.group.empty()) {
    std::cerr << "avspeech fleet: --kiosk or --group, not both\n";
    return 2;
  }
  v1::FleetCommand command;
  v1::Request& request = *command.mutable_request();
  if (action == "say") {
    if (argument.empty()) return std::cerr << "avspeech fleet say: no text\n", 2;
    request.mutable_speak()->set_text(argument);
    request.mutable_speak()->set_voice(voice);
  } else if (action == "stop") {
    request.mutable_stop();
  } else if (action == "pause") {
    request.mutable_pause();
  } else if (action == "resume") {
    request.mutable_resume();
  } else if (action == "calibrate") {
    request.mutable_calibrate();
  } else if (action == "expression") {
    std::string name = "EMOTION_" + argument;
    for (auto& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    v1::Emotion emotion;
    if (!v1::Emotion_Parse(name, &emotion)) return std::cerr << "avspeech fleet: unknown emotion \"" << argument << "\"\n", 2;
    request.mutable_set_expression()->set_emotion(emotion);
    request.mutable_set_expression()->set_intensity_percent(100);
  } else if (action == "send") {
    if (parse_json_message(argument, command) && parse_json_message(argument, request)) {
      std::cerr << "avspeech fleet send: not a FleetCommand or a Request in JSON\n";
      return 2;
    }
  } else if (action != "status") {
    std::cerr << "avspeech fleet: unknown action \"" << action << "\"\n";
    return 2;
  }
  FleetClient client(o);
  const auto statuses = client.statuses();
  if (action == "status") {
    // With defaults: a kiosk that went away shows "online":false, not nothing.
    for (const auto& [name, s] : statuses) std::cout << to_json_text(s, true) << std::endl;
    return 0;
  }
  if (command.id().empty()) command.set_id(fresh_id());
  command.set_words(command.words() || o.words);
  if (o.start_in_ms >= 0) *command.mutable_start_at() = wall_clock_in(o.start_in_ms);
  if (o.not_after_ms > 0) *command.mutable_not_after() = wall_clock_in(o.not_after_ms);
  const bool speaks = request.has_speak() || request.has_calibrate();
  return client.run(command, client.targets(statuses), o.wait && speaks);
}

}  // namespace avspeech::cli
