#pragma once
// avspeechd's options: the same names on the command line and in the config file
// (`name = value` lines, see deploy/avspeechd.conf).
#include <chrono>
#include <string>
#include <vector>

#include "server/audio/audio_output.hpp"
#include "server/fleet/fleet_options.hpp"
#include "server/net/session.hpp"
#include "server/service/speech_service.hpp"

namespace avspeech {

struct DaemonOptions {
  std::vector<std::string> listen;   // ADDRESS:PORT, repeatable; default 127.0.0.1:5710
  std::string port_file;             // write the bound ports here (for scripts using port 0)
  std::string truth_log;             // virtual output: its DAC record, written on exit
  std::chrono::milliseconds output_latency{0};  // after the device, unknown to it (HDMI, Bluetooth)
  std::string data_dir;
  std::string log_level = "info";
  bool displays_without_token = true;
  AudioOutputOptions audio;
  ServiceOptions service;
  SessionLimits session;
  fleet::FleetOptions fleet;
  std::size_t max_connections = 4096;
};

// Parses argv (and the --config file it names). Returns false after printing help or an
// error; `status` is then the exit status.
bool parse_daemon_options(int argc, char** argv, DaemonOptions& options, int& status);

}  // namespace avspeech
