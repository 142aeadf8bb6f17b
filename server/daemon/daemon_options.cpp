#include "server/daemon/daemon_options.hpp"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <limits>

#include <sys/resource.h>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio/ip/address.hpp>

#include "common/options_file.hpp"
#include "common/secret_file.hpp"

namespace po = boost::program_options;

namespace avspeech {

bool parse_daemon_options(int argc, char** argv, DaemonOptions& o, int& status) {
  std::string config, token_file;
  std::size_t max_message_kb = 0, max_queue_kb = 0, send_buffer_kb = 0;
  std::size_t stream_buffer_kb = 0, stream_fragment_kb = 0;
  int stream_idle_ms = 0;
  int hello_timeout_ms = 0, frame_timeout_ms = 0;
  int output_latency_ms = 0, click_ms = 0, lead_in_ms = 0;
  double click_volume_percent = 0;
  int mqtt_keepalive_s = 0;
  int web_idle_timeout_s = 0;
  std::string web_root;
  ClickTrackOptions& clicks = o.service.calibration;
  po::options_description d("avspeechd options (the config file takes the same names)");
  d.add_options()
      ("help,h", "show this help")
      ("config", po::value(&config), "read options from this file (command line wins)")
      ("listen", po::value(&o.listen)->composing(), "ADDRESS:PORT to listen on, repeatable (default 127.0.0.1:5710)")
      ("port-file", po::value(&o.port_file),
       "write the bound port(s) to this file, one per line: the TCP ports, then \"web PORT\" lines")
      ("web-listen", po::value(&o.web_listen)->composing(),
       "ADDRESS:PORT for the browser display (/) and control page (/control) and their WebSocket (/ws), "
       "repeatable (default 127.0.0.1:5711; none: no web)")
      ("web-root", po::value(&web_root), "directory of the web pages (default: the data directory's web/)")
      ("web-allowed-origin", po::value(&o.web.allowed_origins)->composing(),
       "a page origin besides the server's own that may open the WebSocket (e.g. https://kiosk.example.org "
       "behind a TLS proxy; its host becomes a name the server answers to), repeatable")
      ("web-host", po::value(&o.web.hosts)->composing(),
       "a host name the web listener answers to (the Host header), besides its listen addresses and localhost, "
       "e.g. kiosk.local; other names are refused (421), against DNS rebinding; repeatable")
      ("web-trusted-proxy", po::value(&o.web.trusted_proxies)->composing(),
       "the address of a reverse proxy whose X-Forwarded-For (or Forwarded) header names the client, for the log "
       "and the limits per address; repeatable")
      ("web-max-page-connections", po::value(&o.web.max_page_connections)->default_value(64),
       "HTTP connections that are not WebSockets; a new one closes the one idle longest")
      ("web-idle-timeout-s", po::value(&web_idle_timeout_s)->default_value(30),
       "a silent WebSocket is pinged after this long, and dropped after twice this")
      ("token", po::value(&o.service.token), "access token that control clients must present")
      ("token-file", po::value(&token_file),
       "read the access token from this file's first line (keeps it out of the process list)")
      ("displays-without-token", po::value(&o.displays_without_token)->default_value(true),
       "let displays connect without the token (read-only)")
      ("name", po::value(&o.service.name)->default_value("avspeechd"), "server name sent to clients")
      ("life-seed", po::value(&o.service.life_seed),
       "the seed every display draws the face's head motion, gaze and blinks from (default: a random one)")
      ("default-voice", po::value(&o.service.default_voice),
       "voice for Speak requests that name none (checked at start; default: eSpeak NG's)")
      ("output", po::value(&o.audio.output)->default_value("auto"), "audio output: auto, portaudio or virtual")
      ("device", po::value(&o.audio.device), "PortAudio output device name (default: the default device)")
      ("device-latency-ms", po::value(&o.audio.device_latency_ms)->default_value(0), "suggested device latency")
      ("virtual-latency-ms", po::value(&o.audio.virtual_latency_ms)->default_value(50), "virtual sink output latency")
      ("virtual-drift-ppm", po::value(&o.audio.virtual_drift_ppm)->default_value(0), "virtual sink clock drift")
      ("output-latency-ms", po::value(&output_latency_ms)->default_value(0),
       "extra output latency beyond what the device reports (HDMI, Bluetooth): every DAC time published moves this "
       "much later, so every display shifts its face by it")
      ("input-device", po::value(&o.input.device),
       "live input: a PortAudio input device (a name or a unique part of it: a microphone, or \"pulse\" with "
       "PULSE_SOURCE naming a PulseAudio source or monitor) whose voice is played as utterances, with the lips "
       "it makes (default: none)")
      ("input-rate", po::value(&o.input.sample_rate)->default_value(16000), "live input: the capture's sample rate, Hz")
      ("input-voice", po::value(&o.input.voice),
       "live input: the language it hears, as a voice name or language code (default: the default voice's); "
       "phone recognition knows English only, other languages get lips from the loudness")
      ("list-input-devices", po::bool_switch(&o.input.list_devices), "print PortAudio's input devices and exit")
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
      ("send-batch", po::value(&o.send_batch)->default_value(true),
       "send the TCP writes that start together in one io_uring submission (off: one system call each)")
      ("max-connections", po::value(&o.max_connections)->default_value(4096),
       "clients at once that do not hold the token (those that do always get in)")
      ("max-unauthenticated", po::value(&o.connections.max_unauthenticated)->default_value(64),
       "connections that have not said hello yet; a new one closes the oldest")
      ("hello-timeout-ms", po::value(&hello_timeout_ms)->default_value(10000), "time a client has to say hello")
      ("frame-timeout-ms", po::value(&frame_timeout_ms)->default_value(30000),
       "time to finish a message once begun, either way (slow or stalled peers are dropped)")
      ("max-message-kb", po::value(&max_message_kb)->default_value(2048), "largest message a client may send")
      ("max-text-kb", po::value(&o.service.max_text_bytes)->default_value(1024), "longest text to speak, KiB")
      ("max-queue-kb", po::value(&max_queue_kb)->default_value(8192), "unsent data per client before it is dropped")
      ("send-buffer-kb", po::value(&send_buffer_kb)->default_value(256),
       "the kernel's send buffer per client connection, KiB, beside its queue (0: the kernel's own, up to 4 MiB)")
      ("max-queued-utterances", po::value(&o.service.max_queued_utterances)->default_value(64), "speech queue length")
      ("stream-buffer-kb", po::value(&stream_buffer_kb)->default_value(64),
       "streamed text per stream that has arrived and is not yet spoken, KiB (more is refused: QUEUE_FULL)")
      ("stream-fragment-kb", po::value(&stream_fragment_kb)->default_value(16), "largest AppendStream fragment, KiB")
      ("max-streams-per-client", po::value(&o.service.streams.max_per_client)->default_value(4),
       "streams one connection may have open")
      ("stream-idle-ms", po::value(&stream_idle_ms)->default_value(30000),
       "an open stream that gets no text for this long is closed (what arrived is spoken)")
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
    // Doubles: a value beyond these (or NaN) would overflow the nanosecond durations made of it.
    const auto real_in_range = [](const char* name, double value, double lo, double hi) {
      if (!(value >= lo && value <= hi))
        throw po::error(std::string("--") + name + " must be " + std::to_string(static_cast<int>(lo)) + ".." +
                        std::to_string(static_cast<int>(hi)));
    };
    real_in_range("device-latency-ms", o.audio.device_latency_ms, 0, 5000);
    real_in_range("virtual-latency-ms", o.audio.virtual_latency_ms, 0, 5000);
    real_in_range("virtual-drift-ppm", o.audio.virtual_drift_ppm, -10000, 10000);
    if (click_ms < 1 || click_ms > 100) throw po::error("--calibration-click-ms must be 1..100");
    if (lead_in_ms < 0 || lead_in_ms > 10000) throw po::error("--calibration-lead-in-ms must be 0..10000");
    if (click_volume_percent < 0 || click_volume_percent > 100)
      throw po::error("--calibration-click-volume must be 0..100");
    const auto in_range = [](const char* name, std::size_t value, std::size_t lo, std::size_t hi) {
      if (value < lo || value > hi)
        throw po::error(std::string("--") + name + " must be " + std::to_string(lo) + ".." + std::to_string(hi) +
                        ", not " + std::to_string(value));
    };
    in_range("input-rate", static_cast<std::size_t>(std::max(o.input.sample_rate, 0)), 8000, 192000);
    in_range("max-message-kb", max_message_kb, 1, 64 * 1024);
    in_range("max-queue-kb", max_queue_kb, 1, 1024 * 1024);
    in_range("send-buffer-kb", send_buffer_kb, 0, 64 * 1024);
    // A late joiner gets an utterance's timeline in one message, which clients take up to
    // protocol::kMaxServerMessageBytes: 2 MiB of English text makes some 52 MB of it.
    in_range("max-text-kb", o.service.max_text_bytes, 1, 2048);
    in_range("max-connections", o.max_connections, 1, 1'000'000);
    in_range("max-unauthenticated", o.connections.max_unauthenticated, 1, 100'000);
    in_range("web-max-page-connections", o.web.max_page_connections, 1, 100'000);
    for (const auto& proxy : o.web.trusted_proxies) {
      boost::system::error_code ec;
      boost::asio::ip::make_address(proxy, ec);
      if (ec) throw po::error("--web-trusted-proxy: " + proxy + " is not an IP address");
    }
    in_range("max-queued-utterances", o.service.max_queued_utterances, 1, 100'000);
    in_range("stream-buffer-kb", stream_buffer_kb, 1, 2048);
    in_range("stream-fragment-kb", stream_fragment_kb, 1, 2048);
    in_range("max-streams-per-client", o.service.streams.max_per_client, 1, 1000);
    in_range("stream-idle-ms", static_cast<std::size_t>(std::max(stream_idle_ms, 0)), 100, 3'600'000);
    in_range("hello-timeout-ms", static_cast<std::size_t>(std::max(hello_timeout_ms, 0)), 100, 3'600'000);
    in_range("frame-timeout-ms", static_cast<std::size_t>(std::max(frame_timeout_ms, 0)), 100, 3'600'000);
    if (!token_file.empty()) {
      if (!o.service.token.empty()) throw po::error("give --token or --token-file, not both");
      try {
        o.service.token = read_secret_file(token_file, "--token-file");
      } catch (const std::runtime_error& e) {
        throw po::error(e.what());
      }
    }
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
  o.web_listen_given = !o.web_listen.empty();
  if (o.web_listen.empty()) o.web_listen.push_back("127.0.0.1:5711");
  if (o.web_listen.size() == 1 && o.web_listen.front() == "none") o.web_listen.clear();
  if (!web_root.empty()) o.web.roots.push_back(web_root);  // none: found beside the other data files at start
  o.web.idle_timeout = std::chrono::seconds(std::clamp(web_idle_timeout_s, 5, 3600));
  o.service.max_text_bytes *= 1024;
  o.service.streams.max_unspoken_bytes = stream_buffer_kb * 1024;
  o.service.streams.max_fragment_bytes = stream_fragment_kb * 1024;
  o.service.streams.idle_timeout = std::chrono::milliseconds(stream_idle_ms);
  o.session.max_message_bytes = max_message_kb * 1024;
  o.session.max_queued_bytes = max_queue_kb * 1024;
  o.session.kernel_send_buffer_bytes = send_buffer_kb * 1024;
  o.session.hello_timeout = std::chrono::milliseconds(hello_timeout_ms);
  o.session.frame_timeout = std::chrono::milliseconds(frame_timeout_ms);
  o.service.max_clients = o.max_connections;
  o.connections.max_sockets = o.max_connections + kTokenHolderReserve + o.connections.max_unauthenticated;
  return true;
}

std::optional<std::string> fit_to_descriptor_limit(DaemonOptions& o) {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return std::nullopt;
  if (limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    if (setrlimit(RLIMIT_NOFILE, &limit) != 0) getrlimit(RLIMIT_NOFILE, &limit);
  }
  if (limit.rlim_cur == RLIM_INFINITY) return std::nullopt;
  const auto available = static_cast<std::size_t>(limit.rlim_cur);
  // Beside the connections of the protocol: every listener, and the web's page connections.
  const std::size_t listeners = o.listen.size() + o.web_listen.size();
  std::size_t& pages = o.web.max_page_connections;
  if (o.web_listen.empty()) pages = 0;
  const std::size_t besides = kDescriptorsBesidesConnections + listeners;
  const std::size_t needed = o.connections.max_sockets + besides + pages;
  if (needed <= available) return std::nullopt;
  // Keep the proportions: an eighth for pages, of the rest a quarter for peers that have not
  // said hello, a little for token holders.
  std::size_t room = available > besides ? available - besides : 0;
  if (room < 16) throw std::runtime_error("the open-file limit (" + std::to_string(available) + ") is too low to serve");
  if (!o.web_listen.empty()) pages = std::min(pages, std::max<std::size_t>(room / 8, 1));
  room -= pages;
  o.connections.max_unauthenticated = std::min(o.connections.max_unauthenticated, std::max<std::size_t>(room / 4, 1));
  const std::size_t reserve = std::min(kTokenHolderReserve, room / 8);
  o.max_connections = room - o.connections.max_unauthenticated - reserve;
  o.service.max_clients = o.max_connections;
  o.connections.max_sockets = room;
  return "the open-file limit is " + std::to_string(available) + " (raise LimitNOFILE or ulimit -n for more): serving " +
         std::to_string(o.max_connections) + " clients without the token, " + std::to_string(reserve) +
         " more with it, " + std::to_string(o.connections.max_unauthenticated) + " connections before their hello" +
         (o.web_listen.empty() ? std::string() : " and " + std::to_string(pages) + " web page connections");
}

}  // namespace avspeech
