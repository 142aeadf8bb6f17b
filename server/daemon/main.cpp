// avspeechd: the speech server. Speaks what control clients ask for and publishes, to
// every display, the timeline and the audio clock of what it plays.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <random>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/data_files.hpp"
#include "server/daemon/daemon_options.hpp"
#include "common/speech_engine/audio/portaudio_capture.hpp"
#include "common/speech_engine/audio/portaudio_sink.hpp"
#include "common/speech_engine/audio/virtual_sink.hpp"
#include "server/fleet/fleet_bridge.hpp"
#include "common/speech_engine/listen/audio_utterance.hpp"
#include "common/speech_engine/listen/listen_data.hpp"
#include "server/live/live_input.hpp"
#include "server/net/tcp_server.hpp"
#include "server/web/web_content.hpp"
#include "server/web/web_server.hpp"

namespace {

// --truth-log: what the virtual DAC played when, the reference the sync benchmark measures
// displays against.
void write_truth_log(const avspeech::AudioSink& sink, const std::string& path, avspeech::Logger& log) {
  const auto* device = dynamic_cast<const avspeech::VirtualSink*>(&sink);
  if (!device) return log.warn("--truth-log: only the virtual sink keeps a record; nothing written");
  std::ofstream out(path);
  device->write_record(out);
  if (!out) log.error("--truth-log: cannot write " + path);
}

// --list-input-devices: what --input-device can name.
int list_input_devices() {
  try {
    const avspeech::PortAudioSystem system;
    const auto devices = system.input_devices();
    if (devices.empty()) std::cout << "PortAudio has no input devices here\n";
    for (const auto& d : devices)
      std::cout << d.name << "  (" << d.host_api << ", " << d.max_input_channels << " channels, "
                << static_cast<int>(d.default_sample_rate) << " Hz" << (d.is_default ? ", the default" : "") << ")\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "avspeechd: " << e.what() << "\n";
    return 1;
  }
}

// The sink's own output latency, for the live input's account of its delay.
double sink_latency_s(const avspeech::AudioSink& sink, const avspeech::AudioOutputOptions& options) {
  if (const auto* device = dynamic_cast<const avspeech::PortAudioSink*>(&sink)) return device->reported_latency_s();
  if (dynamic_cast<const avspeech::VirtualSink*>(&sink)) return options.virtual_latency_ms / 1000;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace avspeech;
  DaemonOptions options;
  int status = 0;
  if (!parse_daemon_options(argc, argv, options, status)) return status;
  if (options.input.list_devices) return list_input_devices();
  const auto level = parse_log_level(options.log_level);
  if (!level) {
    std::cerr << "avspeechd: unknown log level \"" << options.log_level << "\"\n";
    return 2;
  }
  Logger log("avspeechd", *level);
  const ProtobufLogRoute protobuf_log(log);  // one bad message, one rate-limited debug line
  try {
    if (const auto fitted = fit_to_descriptor_limit(options)) log.warn(*fitted);
    bool beyond_loopback = false;
    const auto parse_addresses = [&](const std::vector<std::string>& texts) {
      std::vector<HostPort> parsed;
      for (const auto& text : texts) {
        parsed.push_back(parse_host_port(text));
        boost::system::error_code ec;
        const auto address = boost::asio::ip::make_address(parsed.back().host, ec);
        if (parsed.back().host != "localhost" && (ec || !address.is_loopback())) beyond_loopback = true;
      }
      return parsed;
    };
    const std::vector<HostPort> addresses = parse_addresses(options.listen);
    const std::vector<HostPort> web_addresses = parse_addresses(options.web_listen);
    if (beyond_loopback && options.service.token.empty()) {
      log.error("listening beyond loopback needs --token: control clients must present it");
      return 2;
    }
    if (!options.service.token.empty()) {
      if (options.service.token.size() < kShortToken)
        log.warn("the access token has " + std::to_string(options.service.token.size()) +
                 " characters: a short one can be guessed; make a long random one (docs/kiosk.md): "
                 "head -c 24 /dev/urandom | base64");
      options.service.require_token_for_control = true;
      options.service.require_token_for_display = !options.displays_without_token;
    }

    const VisemeMapping mapping = VisemeMapping::load(find_data_file("visemes/espeak-ipa.json", options.data_dir));
    if (options.service.life_seed == 0)
      options.service.life_seed = (std::uint64_t{std::random_device{}()} << 32) | std::random_device{}();
    options.service.streams.rules = StreamRules::load(find_data_file("speech/streaming.json", options.data_dir));
    // A live voice is recognized from its first utterance on: its decoder is made at start-up.
    options.service.audio.prepare_recognizer =
        !options.input.device.empty() && recognizer_knows_language(options.input.voice);
    // Destroyed in the reverse order: the engine's thread posts its news to the io_context and
    // writes into the sink until the engine has joined it, so both are declared before it.
    // (With the io_context declared after the engine, an utterance that finished synthesizing
    // as the server stopped posted to a destroyed io_context: AddressSanitizer caught it.)
    boost::asio::io_context io;
    std::unique_ptr<AudioSink> sink;
    SpeechEngine::Options engine_options;
    engine_options.limits.max_text_bytes = options.service.max_text_bytes;
    SpeechEngine engine(mapping, engine_options);
    options.service.audio.data = ListenData::load(options.data_dir, engine.sample_rate());
    if (!options.service.default_voice.empty()) {
      SpeechRequest probe;
      probe.text = "a";
      probe.voice = options.service.default_voice;
      try {
        engine.check(probe);
      } catch (const std::invalid_argument& e) {
        log.error(std::string("--default-voice: ") + e.what());
        return 2;
      }
    }
    sink = open_audio_output(options.audio, engine.sample_rate(), log);
    if (options.output_latency.count() > 0) {
      sink->clock().set_extra_output_latency(options.output_latency);
      log.info("extra output latency " + std::to_string(options.output_latency.count()) +
               " ms: every published DAC time is that much later");
    }
    // The live input's device, opened before the server listens so that a wrong name is an
    // exit at start; it records into its ring until the live input, made after the service,
    // starts reading (and drops what came before).
    const LiveInputSettings& live_settings = options.service.audio.input.live;
    std::optional<PortAudioCapture> capture;
    if (!options.input.device.empty()) {
      PortAudioCapture::Options c;
      c.device = options.input.device;
      c.sample_rate = options.input.sample_rate;
      c.latency_s = static_cast<double>(live_settings.capture_latency.count()) / 1000;
      c.buffer_s = static_cast<double>(live_settings.capture_buffer.count()) / 1000;
      try {
        capture.emplace(std::move(c));
      } catch (const std::runtime_error& e) {
        log.error(std::string("--input-device: ") + e.what());
        return 2;
      }
    }

    SpeechService service(io, engine, *sink, log, options.service);
    // Every connection, TCP or WebSocket, is counted by one registry and passed to the service.
    ConnectionRegistry connections(service, log, options.connections);
    TcpServer server(io, connections, log, options.session, options.send_batch);
    std::string ports;
    for (const auto& address : addresses) {
      const auto bound = server.listen(address);
      log.info("listening on " + HostPort{bound.address().to_string(), bound.port()}.text());
      ports += std::to_string(bound.port()) + "\n";
    }
    if (!web_addresses.empty()) web::gather_web_content(options.web, options.data_dir, log);
    web::WebServer web(io, connections, log, options.session, options.web);
    for (const auto& address : web_addresses) {
      try {
        const auto bound = web.listen(address);
        log.info("browser display at http://" + HostPort{bound.address().to_string(), bound.port()}.text() +
                 "/ (control page: /control)");
        ports += "web " + std::to_string(bound.port()) + "\n";
      } catch (const std::runtime_error& e) {
        if (options.web_listen_given) throw;
        log.warn(std::string(e.what()) + " (another avspeechd?); no browser display: give --web-listen to choose");
      }
    }
    if (!options.port_file.empty()) {
      // Written whole, then renamed, so that a reader never sees half a file.
      const std::string partial = options.port_file + ".partial";
      std::ofstream(partial) << ports;
      std::rename(partial.c_str(), options.port_file.c_str());
    }
    service.start();
    // The fleet's MQTT bridge, when a broker is configured: a control client of the service.
    std::optional<mqtt::MosquittoLibrary> mosquitto;
    std::optional<fleet::FleetBridge> fleet;
    if (options.fleet.enabled()) {
      mosquitto.emplace();
      fleet.emplace(io, service, *mosquitto, options.fleet, options.service.token, AVSPEECH_VERSION, log,
                    std::numeric_limits<std::uint64_t>::max());
      fleet->start();
    }
    // The live input, when a device is given: another control client of the service.
    std::optional<live::LiveInput> live_input;
    if (capture) {
      live::LiveInputOptions l;
      l.settings = live_settings;
      // Live audio has no transcript: its lips are recognized, or follow the loudness, with the
      // live look-ahead when the settings give one.
      const LipSource source =
          recognizer_knows_language(options.input.voice) ? LipSource::recognition : LipSource::loudness;
      l.look_ahead = look_ahead_for(options.service.audio.input, source,
                                    live_settings.look_ahead.count() > 0
                                        ? std::optional<std::chrono::milliseconds>(live_settings.look_ahead)
                                        : std::nullopt);
      l.voice = options.input.voice;
      l.token = options.service.token;
      l.sink_latency_s = sink_latency_s(*sink, options.audio);
      l.extra_output_latency = options.output_latency;
      live_input.emplace(io, service, *capture, std::move(l), log, std::numeric_limits<std::uint64_t>::max() - 1);
      live_input->start();
    }

    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](boost::system::error_code ec, int signal) {
      if (ec) return;
      log.info(std::string("received ") + (signal == SIGINT ? "SIGINT" : "SIGTERM") + ": shutting down");
      if (live_input) live_input->stop();
      if (fleet) fleet->stop();
      service.stop();
      server.stop();
      web.stop();
      connections.close_all();
      io.stop();
    });
    io.run();
    if (!options.truth_log.empty()) write_truth_log(*sink, options.truth_log, log);
    log.info("stopped");
    return 0;
  } catch (const std::exception& e) {
    log.error(e.what());
    return 1;
  }
}
