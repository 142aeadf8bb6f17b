#include "server/daemon/daemon_options.hpp"

#include <iostream>

#include "common/options_file.hpp"

namespace po = boost::program_options;

namespace avspeech {

bool parse_daemon_options(int argc, char** argv, DaemonOptions& o, int& status) {
  std::string config;
  std::size_t max_message_kb = 0, max_queue_kb = 0;
  int output_latency_ms = 0, click_ms = 0, lead_in_ms = 0;
  double click_volume_percent = 0;
  int mqtt_keepalive_s = 0;
  ClickTrackOptions& clicks = o.service.calibration;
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
      ("output-latency-ms", po::value(&output_latency_ms)->default_value(0),
       "extra output latency beyond what the device reports (HDMI, Bluetooth): every DAC time published moves this "
       "much later, so every display shifts its face by it")
      ("calibration-click-ms", po::value(&click_ms)->default_value(static_cast<int>(clicks.click_length.count())),
       "length of a calibration click")
      ("calibration-click-hz", po::value(&clicks.click_hz)->default_value(clicks.click_hz),
       "tone inside a calibration click")
      ("calibration-click-volume", po::value(&click_volume_percent)->default_value(clicks.click_volume * 100),
       "a calibration click's peak, percent of full scale")
      ("calibration-lead-in-ms", po::value(&lead_in_ms)->default_value(static_cast<int>(clicks.lead_in.count())),
       "silence before the first calibration click")
      ("truth-log", po::value(&o.truth_log),
       "virtual output: on exit, write what its DAC played when to this file (for measuring sync)")
      ("max-connections", po::value(&o.max_connections)->default_value(4096), "connections at once")
      ("max-message-kb", po::value(&max_message_kb)->default_value(2048), "largest message a client may send")
      ("max-text-kb", po::value(&o.service.max_text_bytes)->default_value(1024), "longest text to speak, KiB")
      ("max-queue-kb", po::value(&max_queue_kb)->default_value(8192), "unsent data per client before it is dropped")
      ("max-queued-utterances", po::value(&o.service.max_queued_utterances)->default_value(64), "speech queue length")
      ("data-dir", po::value(&o.data_dir), "directory holding visemes/espeak-ipa.json")
      ("log-level", po::value(&o.log_level)->default_value("info"), "debug, info, warning, error or off");
  fleet::add_fleet_options(d, o.fleet, mqtt_keepalive_s);
  try {
    po::variables_map vm;
    if (!read_options(argc, argv, d, vm)) {
      std::cout << "usage: avspeechd [options]\n" << d << "\n";
      status = 0;
      return false;
    }
    if (output_latency_ms < 0 || output_latency_ms > 5000) throw po::error("--output-latency-ms must be 0..5000");
    if (click_ms < 1 || click_ms > 100) throw po::error("--calibration-click-ms must be 1..100");
    if (lead_in_ms < 0 || lead_in_ms > 10000) throw po::error("--calibration-lead-in-ms must be 0..10000");
    if (click_volume_percent < 0 || click_volume_percent > 100)
      throw po::error("--calibration-click-volume must be 0..100");
    fleet::finish_fleet_options(argc, argv, o.fleet, mqtt_keepalive_s);
  } catch (const po::error& e) {
    std::cerr << "avspeechd: " << e.what() << "\n" << d << "\n";
    status = 2;
    return false;
  }
  o.audio.keep_record = !o.truth_log.empty();
  o.output_latency = std::chrono::milliseconds(output_latency_ms);
  clicks.click_length = std::chrono::milliseconds(click_ms);
  clicks.lead_in = std::chrono::milliseconds(lead_in_ms);
  clicks.click_volume = click_volume_percent / 100;
  if (o.listen.empty()) o.listen.push_back("127.0.0.1:5710");
  o.service.max_text_bytes *= 1024;
  o.session.max_message_bytes = max_message_kb * 1024;
  o.session.max_queued_bytes = max_queue_kb * 1024;
  return true;
}

}  // namespace avspeech
