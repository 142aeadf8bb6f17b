#pragma once
// The benchmark's command line.
#include <chrono>
#include <string>
#include <vector>

namespace avspeech::many_displays {

struct BenchOptions {
  int displays = 1000;  // on TCP
  // Besides them, displays on the server's WebSocket listener (started with --web-listen),
  // connected among the TCP ones (evenly spread, so they are as far down the server's
  // broadcast as the TCP displays) and reported beside them.
  int websocket_displays = 0;
  int utterances = 5;
  std::string daemon = AVSPEECH_DAEMON_PATH;
  std::string texts = AVSPEECH_MANY_DISPLAYS_TEXTS;
  std::string json_path;
  std::string daemon_log_level = "info";
  // Displays connect one after another this far apart, so that their clock bursts (and so
  // their periodic exchanges) are staggered rather than all at the same instant.
  std::chrono::microseconds connect_spacing{1000};
  std::chrono::milliseconds settle{1000};        // after all are ready, before the first Speak
  std::chrono::milliseconds gap{500};            // between one utterance's end and the next Speak
  std::chrono::milliseconds ready_timeout{20000};  // on top of displays x connect_spacing
  std::chrono::milliseconds utterance_timeout{30000};
  // Capture the server's segments on loopback (PacketTap) for when each first chunk was
  // really sent; off, or without CAP_NET_RAW, only the displays' receive stamps are measured.
  bool packet_tap = true;
};

// Fills `options` from argv; returns false with `status` set when the program should exit
// (--help: 0, a bad option: 2), having printed why.
bool parse_bench_options(int argc, char** argv, BenchOptions& options, int& status);

// The texts to speak: the non-empty lines of the file that do not start with '#'.
std::vector<std::string> read_texts(const std::string& path);

}  // namespace avspeech::many_displays
