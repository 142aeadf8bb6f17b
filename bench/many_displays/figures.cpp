#include "bench/many_displays/figures.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "bench/support/statistics.hpp"
#include "common/json_line.hpp"

namespace avspeech::many_displays {

namespace {

using bench::Summary;
using bench::summarize;

std::vector<double> magnitudes(std::vector<double> values) {
  for (double& v : values) v = std::abs(v);
  return values;
}

template <typename F>
std::vector<double> pooled(const TransportFigures& f, F values_of) {
  std::vector<double> all;
  for (const auto& u : f.utterances) {
    const std::vector<double>& v = values_of(u);
    all.insert(all.end(), v.begin(), v.end());
  }
  return all;
}

int total_missing(const TransportFigures& f) {
  int n = 0;
  for (const auto& u : f.utterances) n += u.missing;
  return n;
}

int total_unseen(const TransportFigures& f) {
  int n = 0;
  for (const auto& u : f.utterances) n += u.unseen;
  return n;
}

// The capture saw every first chunk: its figures are the fan-out's (the receive stamps are
// only upper bounds, see PacketTap).
bool captured_all(const RunFigures& f) {
  const TransportFigures& tcp = f.transports.front();
  return f.packet_tap == "on" && f.packet_tap_dropped == 0 && total_unseen(tcp) == 0 &&
         !pooled(tcp, [](const UtteranceFigures& u) -> const auto& { return u.from_speak_sent_ms; }).empty();
}

int total_incomplete(const TransportFigures& f) {
  int n = 0;
  for (const auto& u : f.utterances) n += u.incomplete;
  return n;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string summary_cells(const Summary& s, int digits) {
  std::ostringstream o;
  o << std::setw(9) << fixed(s.p50, digits) << std::setw(9) << fixed(s.p99, digits) << std::setw(9)
    << fixed(s.max, digits);
  return o.str();
}

struct Target {
  std::string name, key;
  double target, value;
  std::string unit;
  bool met;
};

// Issue 5's targets, for the TCP displays (the first transport).
std::vector<Target> targets(const RunFigures& f) {
  const TransportFigures& tcp = f.transports.front();
  const bool sent = captured_all(f);
  const Summary first = summarize(pooled(tcp, [&](const UtteranceFigures& u) -> const auto& {
    return sent ? u.from_speak_sent_ms : u.from_speak_ms;
  }));
  const Summary clock = summarize(magnitudes(tcp.clock_error_us));
  const double peak_mb = static_cast<double>(f.server_memory_end.peak_kb) / 1024.0;
  const bool everyone = total_missing(tcp) == 0 && tcp.displays_lost == 0 && first.n > 0;
  return {
      {sent ? "every display has the first chunk (max, Speak to sent)"
            : "every display has the first chunk (max, Speak to rx stamp)",
       "first_chunk_max_ms", kFirstChunkTargetMs,
       everyone ? first.max : INFINITY, "ms", everyone && first.max <= kFirstChunkTargetMs},
      {"clock-estimate error, p99 of |error|", "clock_error_p99_us", kClockErrorTargetUs, clock.p99, "us",
       clock.n > 0 && clock.p99 <= kClockErrorTargetUs},
      {"server peak memory (VmHWM)", "server_peak_memory_mb", kPeakMemoryTargetMb, peak_mb, "MB",
       peak_mb <= kPeakMemoryTargetMb},
  };
}

// One transport's displays: their first chunks and their clocks.
void print_transport(const TransportFigures& t, std::ostream& o) {
  o << t.displays << " " << transport_name(t.transport) << " displays\n";
  o << "First timeline chunk at each display, ms (p50 / p99 / max over displays)\n";
  o << "  utt  audio s  displays |  from Speak (sent, lo)  | from Speak (kernel rx) | from Speak (read here) |"
       "  from STARTED (heard)\n";
  const auto row = [&](const std::string& label, double audio_s, std::size_t n, const std::vector<double>& sent,
                       const std::vector<double>& speak, const std::vector<double>& read,
                       const std::vector<double>& started) {
    o << std::setw(5) << label << std::setw(9) << (audio_s > 0 ? fixed(audio_s, 2) : std::string("")) << std::setw(10)
      << n << " |" << (sent.empty() ? std::string(27, ' ') : summary_cells(summarize(sent), 2)) << " |"
      << summary_cells(summarize(speak), 2) << " |" << summary_cells(summarize(read), 2) << " |"
      << summary_cells(summarize(started), 2) << "\n";
  };
  for (const auto& u : t.utterances)
    row(std::to_string(u.id), u.audio_s, u.from_speak_ms.size(), u.from_speak_sent_ms, u.from_speak_ms,
        u.from_speak_read_ms, u.from_started_ms);
  const auto all_speak = pooled(t, [](const UtteranceFigures& u) -> const auto& { return u.from_speak_ms; });
  row("all", 0, all_speak.size(), pooled(t, [](const UtteranceFigures& u) -> const auto& { return u.from_speak_sent_ms; }),
      all_speak, pooled(t, [](const UtteranceFigures& u) -> const auto& { return u.from_speak_read_ms; }),
      pooled(t, [](const UtteranceFigures& u) -> const auto& { return u.from_started_ms; }));
  o << "  missing first chunks: " << total_missing(t) << ", timelines with a gap or no final chunk: "
    << total_incomplete(t) << ", displays lost: " << t.displays_lost
    << (t.first_loss.empty() ? "" : " (first: " + t.first_loss + ")");
  if (t.transport == Transport::tcp) o << ", first chunks the capture did not see: " << total_unseen(t);
  o << "\n";
  o << "  (sent, lo: when the server's segment left on loopback, from a packet capture; kernel rx: the\n"
       "   socket's receive stamp, which TCP moves to a later segment's when two arrive before a read,\n"
       "   so an upper bound here; read here: when this one-thread process got to that display; from\n"
       "   STARTED: negative = before the first sample is heard)\n\n";

  const Summary error = summarize(magnitudes(t.clock_error_us));
  const Summary signed_error = summarize(t.clock_error_us);
  const Summary bound = summarize(t.clock_bound_us);
  o << "Clock estimate (estimated server time − local time; the true offset is 0), us, " << error.n
    << " readings\n";
  o << "  |error| p50 " << fixed(error.p50, 1) << ", p99 " << fixed(error.p99, 1) << ", max " << fixed(error.max, 1)
    << "; signed min " << fixed(signed_error.min, 1) << ", max " << fixed(signed_error.max, 1) << "\n";
  o << "  error bound p50 " << fixed(bound.p50, 1) << ", p99 " << fixed(bound.p99, 1) << ", max "
    << fixed(bound.max, 1) << "; error within its bound: " << t.clock_within_bound << " of " << error.n << "\n\n";
}

}  // namespace

void print_report(const RunFigures& f, std::ostream& o) {
  const auto& m = f.machine;
  o << "avspeech_many_displays  " << m.date << "\n";
  o << "machine: " << m.cpu_model << ", nproc " << m.nproc << ", " << m.kernel << "\n";
  o << "load average before " << m.load_average << ", after " << f.load_average_after << "\n";
  o << f.options.displays << " light displays on TCP and " << f.options.websocket_displays << " on WebSocket ("
    << f.displays_ready << " ready), " << f.options.utterances
    << " utterances; connected, welcomed and clock-burst done in " << fixed(f.connect_s, 2) << " s (server CPU "
    << fixed(f.server_cpu_connect_s, 2) << " s)\n\n";

  o << "packet capture on lo: " << f.packet_tap;
  if (f.packet_tap == "on") o << ", segments dropped: " << f.packet_tap_dropped;
  o << "\n\n";
  for (const auto& t : f.transports) print_transport(t, o);

  const double cpu_percent = f.speaking_s > 0 ? 100.0 * f.server_cpu_speaking_s / f.speaking_s : 0;
  o << "Server (avspeechd)\n";
  o << "  CPU while speaking: " << fixed(f.server_cpu_speaking_s, 2) << " s over " << fixed(f.speaking_s, 2)
    << " s = " << fixed(cpu_percent, 1) << " % of one core (this process: " << fixed(f.own_cpu_speaking_s, 2)
    << " s)\n";
  o << "  memory: VmHWM " << fixed(static_cast<double>(f.server_memory_end.peak_kb) / 1024.0, 1)
    << " MB, VmRSS at the end " << fixed(static_cast<double>(f.server_memory_end.rss_kb) / 1024.0, 1)
    << " MB; VmRSS before the displays " << fixed(static_cast<double>(f.server_rss_before_displays_kb) / 1024.0, 1)
    << " MB, with them (before speaking) " << fixed(static_cast<double>(f.server_rss_with_displays_kb) / 1024.0, 1)
    << " MB\n";
  o << "  shut down: " << f.daemon_exit << "\n\n";

  o << "Targets (issue 5; the TCP displays)\n";
  for (const auto& t : targets(f))
    o << "  " << std::left << std::setw(56) << t.name << std::right << std::setw(10) << fixed(t.value, 2) << " "
      << t.unit << "  target <= " << fixed(t.target, 0) << " " << t.unit << "  " << (t.met ? "met" : "MISSED")
      << "\n";
}

namespace {

// One transport's figures: {"first_chunk": {...}, "clock": {...}}'s two parts.
std::string first_chunk_json(const TransportFigures& t) {
  std::string per_utterance = "[";
  for (const auto& u : t.utterances) {
    if (per_utterance.size() > 1) per_utterance += ",";
    per_utterance += JsonLine()
                         .add("utterance", static_cast<std::uint64_t>(u.id))
                         .add("text", u.text)
                         .add("audio_s", u.audio_s)
                         .add_raw("from_speak_sent_ms", bench::summary_json(summarize(u.from_speak_sent_ms)))
                         .add("unseen", u.unseen)
                         .add_raw("from_speak_ms", bench::summary_json(summarize(u.from_speak_ms)))
                         .add_raw("from_speak_read_ms", bench::summary_json(summarize(u.from_speak_read_ms)))
                         .add_raw("from_started_ms", bench::summary_json(summarize(u.from_started_ms)))
                         .add("missing", u.missing)
                         .add("incomplete", u.incomplete)
                         .str();
  }
  per_utterance += "]";
  const auto pooled_summary = [&](auto values_of) { return bench::summary_json(summarize(pooled(t, values_of))); };
  return JsonLine()
      .add_raw("from_speak_sent_ms",
               pooled_summary([](const UtteranceFigures& u) -> const auto& { return u.from_speak_sent_ms; }))
      .add("unseen", total_unseen(t))
      .add_raw("from_speak_ms", pooled_summary([](const UtteranceFigures& u) -> const auto& { return u.from_speak_ms; }))
      .add_raw("from_speak_read_ms",
               pooled_summary([](const UtteranceFigures& u) -> const auto& { return u.from_speak_read_ms; }))
      .add_raw("from_started_ms",
               pooled_summary([](const UtteranceFigures& u) -> const auto& { return u.from_started_ms; }))
      .add("missing", total_missing(t))
      .add("incomplete", total_incomplete(t))
      .add("displays_lost", t.displays_lost)
      .add_raw("per_utterance", per_utterance)
      .str();
}

std::string clock_json(const TransportFigures& t) {
  return JsonLine()
      .add_raw("abs_error_us", bench::summary_json(summarize(magnitudes(t.clock_error_us))))
      .add_raw("error_us", bench::summary_json(summarize(t.clock_error_us)))
      .add_raw("bound_us", bench::summary_json(summarize(t.clock_bound_us)))
      .add("within_bound", t.clock_within_bound)
      .str();
}

}  // namespace

std::string report_json(const RunFigures& f) {
  const auto& m = f.machine;
  std::string target_list = "[";
  for (const auto& t : targets(f)) {
    if (target_list.size() > 1) target_list += ",";
    JsonLine j;
    j.add("name", t.name).add("key", t.key).add("target", t.target).add("unit", t.unit).add("met", t.met);
    if (std::isfinite(t.value)) j.add("value", t.value);
    else j.add_raw("value", "null");
    target_list += j.str();
  }
  target_list += "]";
  // first_chunk and clock are the TCP displays' (as before there were WebSocket ones);
  // "websocket" holds the same for those, when there were any.
  const TransportFigures& tcp = f.transports.front();
  JsonLine json;
  json
      .add("benchmark", "many_displays")
      .add("date", m.date)
      .add_raw("machine", JsonLine()
                              .add("nproc", static_cast<std::int64_t>(m.nproc))
                              .add("cpu_model", m.cpu_model)
                              .add("kernel", m.kernel)
                              .add("load_average_before", m.load_average)
                              .add("load_average_after", f.load_average_after)
                              .str())
      .add_raw("config", JsonLine()
                             .add("displays", f.options.displays)
                             .add("websocket_displays", f.options.websocket_displays)
                             .add("utterances", f.options.utterances)
                             .add("daemon", f.options.daemon)
                             .add("connect_spacing_us", static_cast<std::int64_t>(f.options.connect_spacing.count()))
                             .add("settle_ms", static_cast<std::int64_t>(f.options.settle.count()))
                             .add("gap_ms", static_cast<std::int64_t>(f.options.gap.count()))
                             .str())
      .add_raw("connect", JsonLine()
                              .add("displays_ready", f.displays_ready)
                              .add("seconds", f.connect_s)
                              .add("server_cpu_s", f.server_cpu_connect_s)
                              .str())
      .add_raw("packet_tap", JsonLine().add("status", f.packet_tap).add("dropped", static_cast<std::int64_t>(f.packet_tap_dropped)).str())
      .add_raw("first_chunk", first_chunk_json(tcp))
      .add_raw("clock", clock_json(tcp))
      .add_raw("server", JsonLine()
                             .add("speaking_s", f.speaking_s)
                             .add("cpu_s", f.server_cpu_speaking_s)
                             .add("cpu_percent_of_one_core",
                                  f.speaking_s > 0 ? 100.0 * f.server_cpu_speaking_s / f.speaking_s : 0.0)
                             .add("vm_hwm_kb", f.server_memory_end.peak_kb)
                             .add("vm_rss_end_kb", f.server_memory_end.rss_kb)
                             .add("vm_rss_before_displays_kb", f.server_rss_before_displays_kb)
                             .add("vm_rss_with_displays_kb", f.server_rss_with_displays_kb)
                             .add("shutdown", f.daemon_exit)
                             .str())
      .add("own_cpu_speaking_s", f.own_cpu_speaking_s)
      .add_raw("targets", target_list);
  for (const auto& t : f.transports)
    if (t.transport == Transport::websocket)
      json.add_raw("websocket", JsonLine()
                                    .add("displays", t.displays)
                                    .add_raw("first_chunk", first_chunk_json(t))
                                    .add_raw("clock", clock_json(t))
                                    .str());
  return json.str();
}

}  // namespace avspeech::many_displays
