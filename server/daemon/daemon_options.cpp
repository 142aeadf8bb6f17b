#include "server/daemon/daemon_options.hpp"

#include <fstream>
#include <iostream>

#include <boost/program_options.hpp>

namespace po = boost::program_options;

namespace avspeech {

bool parse_daemon_options(int argc, char** argv, DaemonOptions& o, int& status) {
  std::string config;
  std::size_t max_message_kb = 0, max_queue_kb = 0;
  po::options_description d("avspeechd options (the config file takes the same names)");
  d.add_options()
      ("help,h", "show this help")
      ("config", po::value(&config), "read options from this file (command line wins)")
      ("listen", po::value(&o.listen)->composing(), "ADDRESS:PORT to listen on, repeatable (default 127.0.0.1:5710)")
      ("port-file", po::value(&o.port_file), "write the bound port(s) to this file, one per line")
      ("token", po::value(&o.service.token), "access token that control clients must present")
      ("displays-without-token", po::value(&o.displays_without_token)->default_value(true),
       "let displays connect without the token (read-only)")
      ("name", po::value(&o.service.name)->default_value("avspeechd"), "server name sent to clients")
      ("output", po::value(&o.audio.output)->default_value("auto"), "audio output: auto, portaudio or virtual")
      ("device", po::value(&o.audio.device), "PortAudio output device name (default: the default device)")
      ("device-latency-ms", po::value(&o.audio.device_latency_ms)->default_value(0), "suggested device latency")
      ("virtual-latency-ms", po::value(&o.audio.virtual_latency_ms)->default_value(50), "virtual sink output latency")
      ("virtual-drift-ppm", po::value(&o.audio.virtual_drift_ppm)->default_value(0), "virtual sink clock drift")
      ("truth-log", po::value(&o.truth_log),
       "virtual output: on exit, write what its DAC played when to this file (for measuring sync)")
      ("max-connections", po::value(&o.max_connections)->default_value(4096), "connections at once")
      ("max-message-kb", po::value(&max_message_kb)->default_value(2048), "largest message a client may send")
      ("max-text-kb", po::value(&o.service.max_text_bytes)->default_value(1024), "longest text to speak, KiB")
      ("max-queue-kb", po::value(&max_queue_kb)->default_value(8192), "unsent data per client before it is dropped")
      ("max-queued-utterances", po::value(&o.service.max_queued_utterances)->default_value(64), "speech queue length")
      ("data-dir", po::value(&o.data_dir), "directory holding visemes/espeak-ipa.json")
      ("log-level", po::value(&o.log_level)->default_value("info"), "debug, info, warning, error or off");
  try {
    po::variables_map vm;
    po::store(po::parse_command_line(argc, argv, d), vm);
    if (vm.count("help")) {
      std::cout << "usage: avspeechd [options]\n" << d << "\n";
      status = 0;
      return false;
    }
    if (vm.count("config")) {
      std::ifstream file(vm["config"].as<std::string>());
      if (!file) throw po::error("cannot read config file " + vm["config"].as<std::string>());
      po::store(po::parse_config_file(file, d), vm);
    }
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "avspeechd: " << e.what() << "\n" << d << "\n";
    status = 2;
    return false;
  }
  o.audio.keep_record = !o.truth_log.empty();
  if (o.listen.empty()) o.listen.push_back("127.0.0.1:5710");
  o.service.max_text_bytes *= 1024;
  o.session.max_message_bytes = max_message_kb * 1024;
  o.session.max_queued_bytes = max_queue_kb * 1024;
  return true;
}

}  // namespace avspeech
