#include "server/fleet/fleet_options.hpp"

#include <string_view>

#include <unistd.h>

#include "common/mqtt/broker_address.hpp"
#include "common/mqtt/fleet_topics.hpp"
#include "common/secret_file.hpp"

namespace po = boost::program_options;

namespace avspeech::fleet {
namespace {

std::string host_name() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0 || name[0] == 0) return "kiosk";
  std::string s(name);
  return s.substr(0, s.find('.'));  // "kiosk-3.example.org" -> "kiosk-3"
}

}  // namespace

void add_fleet_options(po::options_description& d, FleetOptions& o, int& keepalive_s) {
  d.add_options()
      ("mqtt-broker", po::value(&o.broker_url), "fleet control: the MQTT broker, mqtt://HOST[:PORT] or mqtts://HOST[:PORT] "
       "(default: none, no fleet)")
      ("mqtt-kiosk", po::value(&o.kiosk), "this kiosk's name in the fleet's topics (default: the host name)")
      ("mqtt-client-id", po::value(&o.client_id), "MQTT client id (default: avspeechd-KIOSK)")
      ("mqtt-topic-prefix", po::value(&o.topic_prefix)->default_value(o.topic_prefix), "first level(s) of every fleet topic")
      ("mqtt-group", po::value(&o.groups)->composing(), "a group whose commands this kiosk takes, repeatable")
      ("mqtt-username", po::value(&o.username), "user name at the broker")
      ("mqtt-password", po::value(&o.password), "password at the broker: in the config file only")
      ("mqtt-password-file", po::value(&o.password_file), "read the broker password from this file")
      ("mqtt-ca-file", po::value(&o.ca_file), "mqtts: trust the broker certificate this CA file signs "
       "(default: the system's CAs)")
      ("mqtt-ca-dir", po::value(&o.ca_dir), "mqtts: a directory of trusted CA certificates")
      ("mqtt-cert-file", po::value(&o.cert_file), "mqtts: this kiosk's client certificate (PEM)")
      ("mqtt-key-file", po::value(&o.key_file), "mqtts: the client certificate's key (PEM)")
      ("mqtt-keepalive-s", po::value(&keepalive_s)->default_value(static_cast<int>(o.keepalive.count())),
       "MQTT keepalive: the broker declares the kiosk gone (its last will) after 1.5 times this")
      ("mqtt-ha-discovery", po::value(&o.home_assistant_discovery)->default_value(false)->implicit_value(true),
       "publish Home Assistant MQTT discovery configs: the kiosk appears there as a device that speaks, shows its "
       "state and word, changes its expression and stops (docs/fleet.md)")
      ("mqtt-ha-discovery-prefix", po::value(&o.home_assistant_prefix)->default_value(o.home_assistant_prefix),
       "Home Assistant's discovery prefix (its MQTT integration's setting); its birth message is PREFIX/status");
}

void finish_fleet_options(int argc, char** argv, FleetOptions& o, int keepalive_s) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--mqtt-password" || arg.starts_with("--mqtt-password="))
      throw po::error("give the MQTT password in the config file or with --mqtt-password-file, never on the command "
                      "line (every user of the machine can read it there)");
  }
  if (!o.enabled()) return;
  try {
    (void)mqtt::parse_broker_url(o.broker_url);
    if (o.kiosk.empty()) o.kiosk = host_name();
    if (o.client_id.empty()) o.client_id = "avspeechd-" + o.kiosk;
    mqtt::check_topic_level(o.kiosk, "mqtt-kiosk");
    for (const auto& g : o.groups) mqtt::check_topic_level(g, "mqtt-group");
    (void)mqtt::FleetTopics(o.topic_prefix);
    mqtt::check_topic_prefix(o.home_assistant_prefix, "mqtt-ha-discovery-prefix");
  } catch (const std::invalid_argument& e) {
    throw po::error(e.what());
  }
  if (!o.password_file.empty()) {
    try {
      o.password = read_secret_file(o.password_file, "mqtt-password-file");
    } catch (const std::runtime_error& e) {
      throw po::error(e.what());
    }
  }
  if (keepalive_s < 5 || keepalive_s > 3600) throw po::error("--mqtt-keepalive-s must be 5..3600");
  o.keepalive = std::chrono::seconds(keepalive_s);
  if ((o.cert_file.empty()) != (o.key_file.empty()))
    throw po::error("a client certificate needs both mqtt-cert-file and mqtt-key-file");
}

}  // namespace avspeech::fleet
