#pragma once
// avspeechd's options: the same names on the command line and in the config file
// (`name = value` lines, see deploy/avspeechd.conf).
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "common/speech_engine/audio/audio_output.hpp"
#include "server/fleet/fleet_options.hpp"
#include "server/net/tcp_server.hpp"
#include "server/service/speech_service.hpp"
#include "server/web/web_server.hpp"

namespace avspeech {

// Live capture: a PortAudio input device whose sound is played as utterances (server/live/).
struct LiveCaptureOptions {
  std::string device;  // empty: no live input
  int sample_rate = 16000;
  std::string voice;   // the language of what it hears (OpenAudio.voice); empty: the server's default
  bool list_devices = false;  // --list-input-devices: print them and exit
};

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
  ConnectionLimits connections;
  fleet::FleetOptions fleet;
  LiveCaptureOptions input;
  // The browser display and control page: HTTP + WebSocket (default 127.0.0.1:5711; "none": off).
  std::vector<std::string> web_listen;
  bool web_listen_given = false;  // the default address may be taken (another server): then no web, not an exit
  web::WebOptions web;
  bool send_batch = true;  // TCP writes that start together in one io_uring submission
  std::size_t max_connections = 4096;  // clients without the token (ServiceOptions::max_clients)
};

// How many descriptors the server needs beyond its connections (engine, audio, log, timers).
inline constexpr std::size_t kDescriptorsBesidesConnections = 32;
// Connections kept for clients holding the token beyond --max-connections.
inline constexpr std::size_t kTokenHolderReserve = 16;
// A token shorter than this is warned about at start: guessing, not the throttle, is what its length decides.
inline constexpr std::size_t kShortToken = 16;

// Fits the connection limits to the open-file limit (raising the soft limit to the hard one
// first), counting every listener and the web's page connections besides the protocol's
// connections; returns a sentence for the log when it had to lower them, or nothing.
std::optional<std::string> fit_to_descriptor_limit(DaemonOptions& options);

// Parses argv (and the --config file it names). Returns false after printing help or an
// error; `status` is then the exit status.
bool parse_daemon_options(int argc, char** argv, DaemonOptions& options, int& status);

}  // namespace avspeech
