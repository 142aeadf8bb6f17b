#pragma once
// What a run measured, and its report: the table with the targets of issue 5 (for the TCP
// displays), the WebSocket displays' figures beside the TCP ones', and the same figures as
// one JSON object (--json) for the report generator.
#include <cstdint>
#include <string>
#include <vector>

#include "bench/many_displays/bench_options.hpp"
#include "bench/many_displays/light_display.hpp"
#include "bench/many_displays/process_stats.hpp"
#include "bench/support/machine.hpp"
#include "common/time.hpp"

namespace avspeech::many_displays {

// The targets of issue 5.
inline constexpr double kFirstChunkTargetMs = 20;     // every display has the first chunk
inline constexpr double kClockErrorTargetUs = 1000;   // p99 of the clock-estimate error
inline constexpr double kPeakMemoryTargetMb = 64;     // the server's VmHWM

struct UtteranceFigures {
  UtteranceId id = 0;
  std::string text;
  double audio_s = 0;  // FINISHED − STARTED
  // One value per display that received the utterance's first chunk, in ms: from the moment
  // the Speak request was written, by the kernel's receive stamp and by this process's read;
  // and from the STARTED event's DAC time (negative: the chunk came before the first sample
  // was heard).
  std::vector<double> from_speak_ms, from_speak_read_ms, from_started_ms;
  // From the Speak request to when the server's segment carrying the first chunk left on
  // loopback (PacketTap), one per display the capture saw it for; `unseen`: the others.
  std::vector<double> from_speak_sent_ms;
  int unseen = 0;
  int missing = 0;     // displays that never got a chunk of it
  int incomplete = 0;  // displays whose chunks had a gap or no final one
};

// What the displays of one transport saw.
struct TransportFigures {
  Transport transport = Transport::tcp;
  int displays = 0;
  std::vector<UtteranceFigures> utterances;
  // Every display's clock reading at the end of every utterance and at the end, in µs.
  std::vector<double> clock_error_us, clock_bound_us;
  int clock_within_bound = 0;
  int displays_lost = 0;  // connections that failed during the run
  std::string first_loss;
};

struct RunFigures {
  BenchOptions options;
  bench::Machine machine;
  std::string load_average_after;
  int displays_ready = 0;           // of both transports
  std::string packet_tap = "off";   // "on", "off", or why it could not be opened
  unsigned packet_tap_dropped = 0;  // segments the capture lost (its buffer was full)
  double connect_s = 0;             // first connect until every display was welcomed with a clock burst
  double server_cpu_connect_s = 0;  // avspeechd's CPU over the same period
  // TCP first, then WebSocket when there are any (options.websocket_displays).
  std::vector<TransportFigures> transports;
  double speaking_s = 0;           // first Speak until the last FINISHED
  double server_cpu_speaking_s = 0;
  double own_cpu_speaking_s = 0;   // this process, for the displays' side of the load
  std::int64_t server_rss_before_displays_kb = 0;
  std::int64_t server_rss_with_displays_kb = 0;
  MemoryUse server_memory_end;
  std::string daemon_exit;
};

void print_report(const RunFigures& f, std::ostream& out);
std::string report_json(const RunFigures& f);

}  // namespace avspeech::many_displays
