#include "bench/many_displays/bench_options.hpp"

#include <fstream>
#include <iostream>
#include <stdexcept>

#include <boost/program_options.hpp>

namespace po = boost::program_options;

namespace avspeech::many_displays {

bool parse_bench_options(int argc, char** argv, BenchOptions& o, int& status) {
  long spacing_us = o.connect_spacing.count(), settle_ms = o.settle.count(), gap_ms = o.gap.count();
  po::options_description d(
      "avspeech_many_displays: N light displays on one avspeechd while it speaks; prints first-chunk\n"
      "latency, clock-estimate error, server CPU and peak memory against the targets of issue 5");
  d.add_options()
      ("help,h", "show this help")
      ("displays", po::value(&o.displays)->default_value(o.displays), "light display connections on TCP")
      ("websocket-displays", po::value(&o.websocket_displays)->default_value(o.websocket_displays),
       "light displays on the WebSocket listener besides them (reported side by side)")
      ("utterances", po::value(&o.utterances)->default_value(o.utterances), "utterances spoken, one after another")
      ("daemon", po::value(&o.daemon)->default_value(o.daemon), "the avspeechd to start")
      ("texts", po::value(&o.texts)->default_value(o.texts), "file of texts to speak, one per line")
      ("json", po::value(&o.json_path), "also write every figure to this file as one JSON object")
      ("daemon-log-level", po::value(&o.daemon_log_level)->default_value(o.daemon_log_level),
       "avspeechd's --log-level (its log goes to a file, shown on failure)")
      ("connect-spacing-us", po::value(&spacing_us)->default_value(spacing_us), "time between two displays' connects")
      ("settle-ms", po::value(&settle_ms)->default_value(settle_ms), "wait after all displays are ready")
      ("gap-ms", po::value(&gap_ms)->default_value(gap_ms), "wait between utterances")
      ("packet-tap", po::value(&o.packet_tap)->default_value(o.packet_tap),
       "capture the server's segments on lo for when each first chunk was sent (needs CAP_NET_RAW)");
  try {
    po::variables_map vm;
    po::store(po::parse_command_line(argc, argv, d), vm);
    if (vm.count("help")) {
      std::cout << d << "\n";
      status = 0;
      return false;
    }
    po::notify(vm);
    if (o.displays < 1 || o.utterances < 1 || o.websocket_displays < 0 || spacing_us < 0 || settle_ms < 0 || gap_ms < 0)
      throw po::error(
          "--displays and --utterances must be at least 1, --websocket-displays and the times not negative");
  } catch (const po::error& e) {
    std::cerr << "avspeech_many_displays: " << e.what() << "\n" << d << "\n";
    status = 2;
    return false;
  }
  o.connect_spacing = std::chrono::microseconds(spacing_us);
  o.settle = std::chrono::milliseconds(settle_ms);
  o.gap = std::chrono::milliseconds(gap_ms);
  return true;
}

std::vector<std::string> read_texts(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the texts file " + path);
  std::vector<std::string> texts;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() != '#') texts.push_back(line);
  if (texts.empty()) throw std::runtime_error("the texts file " + path + " holds no text");
  return texts;
}

}  // namespace avspeech::many_displays
