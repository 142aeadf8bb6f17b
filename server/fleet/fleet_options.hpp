#pragma once
// avspeechd's fleet options (the mqtt-* lines of avspeechd.conf): which broker, who this
// kiosk is, which groups it belongs to, and how it proves who it is.
#include <chrono>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "server/fleet/command_decoder.hpp"

namespace avspeech::fleet {

struct FleetOptions {
  std::string broker_url;  // mqtt://HOST[:PORT] or mqtts://HOST[:PORT]; empty: no fleet
  std::string kiosk;       // this kiosk's name in topics; default: the host name
  std::string client_id;   // default: "avspeechd-" + kiosk
  std::string topic_prefix = "avspeech";
  std::vector<std::string> groups;
  std::string username;
  std::string password;       // from the config file or password_file, never the command line
  std::string password_file;
  std::string ca_file, ca_dir, cert_file, key_file;
  std::chrono::seconds keepalive{30};
  std::size_t remembered_commands = 4096;            // ids kept to drop redelivered commands
  std::size_t remembered_command_bytes = 1 << 20;    //   and their bytes, at most
  CommandLimits command_limits;                      // a command's bytes, its id's bytes
  // Home Assistant's MQTT discovery (docs/fleet.md, "Home Assistant"): retained configs
  // under this prefix make the kiosk a device there, commanded on P/kiosk/K/ha/...
  bool home_assistant_discovery = false;
  std::string home_assistant_prefix = "homeassistant";

  bool enabled() const { return !broker_url.empty(); }
};

void add_fleet_options(boost::program_options::options_description& description, FleetOptions& options,
                       int& keepalive_s);

// After parsing: refuses a password given on the command line (it would show in
// /proc/PID/cmdline and in shell history), reads password_file, fills the defaults and
// checks that the names can be topic levels. Throws boost::program_options::error.
void finish_fleet_options(int argc, char** argv, FleetOptions& options, int keepalive_s);

}  // namespace avspeech::fleet
