// avspeech_bench: prints how fast the speech engine synthesizes against libespeak-ng used
// directly, and how long a request takes to reach the sink and the (virtual) DAC. A
// measurement, not a test: it prints figures and never fails on them.
//
// eSpeak NG has one global state per process, so every measurement that uses it runs in a
// child process (this program re-run with --mode ...); the parent only starts them, times
// the espeak-ng command, and reports.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <poll.h>
#include <signal.h>

#include "bench/engine/bench_config.hpp"
#include "bench/engine/child_process.hpp"
#include "bench/engine/cpu_pinning.hpp"
#include "bench/engine/modes.hpp"
#include "bench/engine/texts.hpp"
#include "bench/support/clocks.hpp"
#include "bench/support/machine.hpp"
#include "bench/support/statistics.hpp"
#include "common/json_line.hpp"

#ifndef AVSPEECH_BENCH_BUILD_TYPE
#define AVSPEECH_BENCH_BUILD_TYPE "unknown"
#endif

namespace avspeech::bench {
namespace {

constexpr double kOverheadTargetPercent = 10.0;
constexpr double kLatencyTargetMs = 5.0;

const char* kUsage =
    "usage: avspeech_bench [--json FILE] [--rtf-processes N] [--rtf-calls N] [--requests N]\n"
    "                      [--warmup-requests N] [--long-words N] [--cli-runs N]\n"
    "                      [--sink-latency-ms N] [--sink-period-ms N] [--buffer-ms N] [--cpu N]\n"
    "Prints synthesis speed (SpeechEngine against libespeak-ng used directly) and the latency\n"
    "from a speak request to the first sample at the sink and at the virtual DAC.\n";

std::vector<std::vector<std::string>> records(const std::string& output) {
  std::vector<std::vector<std::string>> out;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::vector<std::string> fields;
    for (std::string w; words >> w;) fields.push_back(w);
    if (!fields.empty()) out.push_back(std::move(fields));
  }
  return out;
}

// Runs this program in `mode`; returns its records, or nullopt when it failed.
std::optional<std::vector<std::vector<std::string>>> run_mode(const std::string& mode, const Config& config,
                                                                int cpu = -1) {
  std::vector<std::string> argv = {self_path(), "--mode", mode};
  for (auto& a : config.child_args()) argv.push_back(a);
  if (cpu >= 0) {
    argv.push_back("--cpu");
    argv.push_back(std::to_string(cpu));
  }
  Child child = spawn_piped(argv);
  std::string output;
  const int status = finish_child(child, output);
  if (status != 0) {
    std::cerr << "avspeech_bench: --mode " << mode << " exited with status " << status << "\n";
    return std::nullopt;
  }
  return records(output);
}

// ---------------------------------------------------------------------------------------
// 1. Real-time factor

struct Call {
  int index = 0;
  std::int64_t samples = 0, cpu_ns = 0, wall_ns = 0, setup_cpu_ns = 0, setup_wall_ns = 0;
};

struct Side {
  std::vector<Call> calls;  // timed paragraph calls (index >= 1) of every process
  std::vector<double> process_cpu_per_sample;  // per process, in run order: median CPU ns per audio sample
  int sample_rate = 0;
  std::string voice, version;
  int failed_processes = 0;
};

void parse_rtf(const std::vector<std::vector<std::string>>& recs, Side& side) {
  std::vector<double> per_sample;
  for (const auto& r : recs) {
    if (r[0] == "call" && r.size() == 7) {
      Call c{std::stoi(r[1]), std::stoll(r[2]), std::stoll(r[3]), std::stoll(r[4]), std::stoll(r[5]),
             std::stoll(r[6])};
      if (c.index < 1) continue;
      side.calls.push_back(c);
      if (c.samples > 0) per_sample.push_back(static_cast<double>(c.cpu_ns) / static_cast<double>(c.samples));
    } else if (r[0] == "rate" && r.size() >= 2) {
      side.sample_rate = std::stoi(r[1]);
    } else if (r[0] == "voice" && r.size() >= 2) {
      side.voice = r[1];
    } else if (r[0] == "version" && r.size() >= 2) {
      side.version = r[1];
    }
  }
  if (!per_sample.empty()) side.process_cpu_per_sample.push_back(median(per_sample));
}

// Median over process pairs (the i-th raw and the i-th engine process ran one after the
// other) of the engine's extra CPU per audio second, in %: slow drifts of the machine cancel.
double paired_overhead(const Side& raw, const Side& engine) {
  std::vector<double> ratios;
  const std::size_t n = std::min(raw.process_cpu_per_sample.size(), engine.process_cpu_per_sample.size());
  for (std::size_t i = 0; i < n; ++i)
    ratios.push_back((engine.process_cpu_per_sample[i] / raw.process_cpu_per_sample[i] - 1.0) * 100.0);
  return median(ratios);
}

struct SideFigures {
  Summary rtf_cpu, rtf_wall, cpu_ms, wall_ms, setup_cpu_ms;
  Summary rtf_cpu_with_setup, rtf_wall_with_setup;
  double audio_s = 0;
};

SideFigures figures(const Side& side) {
  SideFigures f;
  std::vector<double> rtf_cpu, rtf_wall, cpu_ms, wall_ms, setup_ms, rtf_cpu_setup, rtf_wall_setup, audio;
  const double rate = side.sample_rate > 0 ? side.sample_rate : 22050;
  for (const Call& c : side.calls) {
    const double audio_s = static_cast<double>(c.samples) / rate;
    audio.push_back(audio_s);
    rtf_cpu.push_back(audio_s / (static_cast<double>(c.cpu_ns) * 1e-9));
    rtf_wall.push_back(audio_s / (static_cast<double>(c.wall_ns) * 1e-9));
    rtf_cpu_setup.push_back(audio_s / (static_cast<double>(c.cpu_ns + c.setup_cpu_ns) * 1e-9));
    rtf_wall_setup.push_back(audio_s / (static_cast<double>(c.wall_ns + c.setup_wall_ns) * 1e-9));
    cpu_ms.push_back(static_cast<double>(c.cpu_ns) * 1e-6);
    wall_ms.push_back(static_cast<double>(c.wall_ns) * 1e-6);
    setup_ms.push_back(static_cast<double>(c.setup_cpu_ns) * 1e-6);
  }
  f.rtf_cpu = summarize(rtf_cpu);
  f.rtf_wall = summarize(rtf_wall);
  f.rtf_cpu_with_setup = summarize(rtf_cpu_setup);
  f.rtf_wall_with_setup = summarize(rtf_wall_setup);
  f.cpu_ms = summarize(cpu_ms);
  f.wall_ms = summarize(wall_ms);
  f.setup_cpu_ms = summarize(setup_ms);
  f.audio_s = median(audio);
  return f;
}

// Whether both sides produced the same number of samples at every call position.
bool identical_audio(const Side& a, const Side& b, std::string& detail) {
  std::map<int, std::pair<std::vector<std::int64_t>, std::vector<std::int64_t>>> by_index;
  for (const Call& c : a.calls) by_index[c.index].first.push_back(c.samples);
  for (const Call& c : b.calls) by_index[c.index].second.push_back(c.samples);
  bool same = true;
  std::ostringstream s;
  for (auto& [index, pair] : by_index) {
    auto all = pair.first;
    all.insert(all.end(), pair.second.begin(), pair.second.end());
    const auto [lo, hi] = std::minmax_element(all.begin(), all.end());
    if (all.empty()) continue;
    s << (index > 1 ? ", " : "") << "call " << index << ": ";
    if (*lo == *hi) {
      s << *lo;
    } else {
      same = false;
      s << *lo << ".." << *hi;
    }
  }
  detail = s.str();
  return same;
}

// ---------------------------------------------------------------------------------------
// 2. Latency

struct LatencyCase {
  std::vector<double> submit_ms, started_ms, handed_ms, dac_raw_ms, dac_ms, pulled_ms, cancel_ms;
  std::vector<std::vector<double>> warm;  // per warm-up request: handed, dac_raw
  int missed = 0;
};

struct LatencyRun {
  std::map<std::string, LatencyCase> cases;
  std::string sink;
  int failures = 0;
  bool ok = false;
};

LatencyRun parse_latency(const std::vector<std::vector<std::string>>& recs, const Config& config) {
  LatencyRun run;
  run.ok = true;
  for (const auto& r : recs) {
    if (r[0] == "sink") {
      std::string d;
      for (std::size_t i = 1; i < r.size(); ++i) d += (i > 1 ? " " : "") + r[i];
      run.sink = d;
    } else if (r[0] == "failures" && r.size() >= 2) {
      run.failures = std::stoi(r[1]);
    } else if (r[0] == "lat" && r.size() == 9) {
      LatencyCase& c = run.cases[r[1]];
      const bool warm = r[2] == "1";
      const auto ms = [](const std::string& v) { return static_cast<double>(std::stoll(v)) * 1e-6; };
      const std::int64_t handed = std::stoll(r[6]), dac = std::stoll(r[7]), cancel = std::stoll(r[8]);
      if (warm) {
        c.warm.push_back({ms(r[6]), ms(r[7])});
        continue;
      }
      if (handed < 0 || dac < 0) {
        ++c.missed;
        continue;
      }
      c.submit_ms.push_back(ms(r[4]));
      c.started_ms.push_back(ms(r[5]));
      c.handed_ms.push_back(ms(r[6]));
      c.dac_raw_ms.push_back(ms(r[7]));
      c.dac_ms.push_back(ms(r[7]) - config.sink_latency_ms);
      c.pulled_ms.push_back(ms(r[7]) - config.sink_latency_ms + config.sink_period_ms);
      if (cancel >= 0) c.cancel_ms.push_back(static_cast<double>(cancel) * 1e-6);
    }
  }
  return run;
}

// ---------------------------------------------------------------------------------------
// The espeak-ng command: spawn to first byte on its stdout.

struct CliFigures {
  std::vector<double> first_byte_ms, exit_ms;
  std::size_t bytes = 0;
  int failures = 0;
  std::string command;
};

CliFigures time_cli(const Config& config) {
  CliFigures f;
  const std::vector<std::string> argv = {"espeak-ng", "-v", "en-us", "-s", "175", "--stdout", sentence_text()};
  for (const auto& a : argv) f.command += (f.command.empty() ? "" : " ") + (a.find(' ') != std::string::npos ? "\"" + a + "\"" : a);
  for (int run = 0; run < config.cli_runs; ++run) {
    const std::int64_t t0 = wall_ns();
    Child child;
    try {
      child = spawn_piped(argv);
    } catch (const std::exception& e) {
      std::cerr << "avspeech_bench: " << e.what() << "\n";
      ++f.failures;
      break;
    }
    pollfd p{child.out_fd, POLLIN, 0};
    const int ready = poll(&p, 1, 10'000);
    const std::int64_t t1 = wall_ns();
    std::string output;
    const int status = finish_child(child, output);
    const std::int64_t t2 = wall_ns();
    if (ready != 1 || status != 0 || output.size() <= 44) {
      ++f.failures;
      continue;
    }
    f.first_byte_ms.push_back(static_cast<double>(t1 - t0) * 1e-6);
    f.exit_ms.push_back(static_cast<double>(t2 - t0) * 1e-6);
    f.bytes = output.size();
  }
  return f;
}

// ---------------------------------------------------------------------------------------
// Output

std::string fmt(double v, int decimals = 2) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

std::string range(const Summary& s, int decimals) {
  return fmt(s.p50, decimals) + " (" + fmt(s.min, decimals) + "-" + fmt(s.max, decimals) + ")";
}

std::string pad(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

std::string side_json(const SideFigures& f) {
  return JsonLine()
      .add_raw("audio_s_per_cpu_s", summary_json(f.rtf_cpu))
      .add_raw("audio_s_per_wall_s", summary_json(f.rtf_wall))
      .add_raw("cpu_ms_per_call", summary_json(f.cpu_ms))
      .add_raw("wall_ms_per_call", summary_json(f.wall_ms))
      .str();
}

int run_all(const Config& given) {
  Config config = given;
  const Machine machine = describe_machine();
  const std::string& load_before = machine.load_average;
  // Processes stay on the CPU they start on, and the CPUs of a VM need not be equally fast
  // (here one was 30 % slower than the other): both sides run on one CPU, and each CPU's
  // speed is shown.
  const std::vector<int> cpus = allowed_cpus();
  if (config.cpu < 0 && !cpus.empty()) config.cpu = cpus.back();
  std::cerr << "avspeech_bench: per-CPU check...\n";
  std::vector<std::pair<int, double>> cpu_speed;  // CPU, raw CPU ms per paragraph call
  Config check = config;
  check.rtf_calls = 1;
  for (std::size_t i = 0; i < cpus.size() && i < 8; ++i) {
    if (const auto recs = run_mode("raw-rtf", check, cpus[i])) {
      Side s;
      parse_rtf(*recs, s);
      if (!s.calls.empty()) cpu_speed.push_back({cpus[i], static_cast<double>(s.calls.front().cpu_ns) * 1e-6});
    }
  }
  std::cerr << "avspeech_bench: synthesis speed (" << config.rtf_processes << " processes per side, CPU "
            << config.cpu << ")...\n";
  Side raw, engine, bare;  // bare: the engine without its prosody track
  for (int i = 0; i < config.rtf_processes; ++i) {
    // Rotate which side goes first, so slow drifts of the machine hit all alike.
    for (int j = 0; j < 3; ++j) {
      const int turn = (i + j) % 3;
      Side& side = turn == 0 ? raw : turn == 1 ? engine : bare;
      const auto recs = run_mode(turn == 0 ? "raw-rtf" : turn == 1 ? "engine-rtf" : "engine-rtf-no-prosody", config, config.cpu);
      if (!recs) {
        ++side.failed_processes;
        continue;
      }
      parse_rtf(*recs, side);
    }
  }
  std::cerr << "avspeech_bench: latency (" << config.requests << " requests per text)...\n";
  const auto latency_recs = run_mode("latency", config);
  LatencyRun latency = latency_recs ? parse_latency(*latency_recs, config) : LatencyRun{};
  // The prosody track delays the first sample by its analysis of the audio before it: the
  // same requests without it say by how much.
  std::cerr << "avspeech_bench: latency without the prosody track...\n";
  const auto bare_latency_recs = run_mode("latency-no-prosody", config);
  LatencyRun bare_latency = bare_latency_recs ? parse_latency(*bare_latency_recs, config) : LatencyRun{};
  std::cerr << "avspeech_bench: espeak-ng command (" << config.cli_runs << " runs)...\n";
  const CliFigures cli = time_cli(config);
  const std::string load_after = load_average();

  const SideFigures rf = figures(raw), ef = figures(engine), bf = figures(bare);
  std::string audio_detail;
  const bool same_audio = identical_audio(raw, engine, audio_detail);
  const double overhead_cpu = (rf.rtf_cpu.p50 / ef.rtf_cpu.p50 - 1.0) * 100.0;
  const double overhead_wall = (rf.rtf_wall.p50 / ef.rtf_wall.p50 - 1.0) * 100.0;
  const double overhead_vs_setup = (rf.rtf_cpu_with_setup.p50 / ef.rtf_cpu.p50 - 1.0) * 100.0;
  const double overhead_paired = paired_overhead(raw, engine);
  const double overhead_best = (rf.rtf_cpu.max / ef.rtf_cpu.max - 1.0) * 100.0;  // fastest call of each side
  const double bare_overhead_cpu = (rf.rtf_cpu.p50 / bf.rtf_cpu.p50 - 1.0) * 100.0;
  // The prosody track's own cost: CPU per second of audio, as a share of one core.
  const double prosody_core_percent = (1.0 / ef.rtf_cpu.p50 - 1.0 / bf.rtf_cpu.p50) * 100.0;
  const std::size_t words = count_words(paragraph_text());
  const std::string long_value = long_text(static_cast<std::size_t>(config.long_words));
  const std::size_t long_words = count_words(long_value);

  // ---- the table
  std::ostream& o = std::cout;
  o << "avspeech_bench  " << machine.date << "\n";
  o << "machine: " << machine.cpu_model << ", nproc " << machine.nproc << ", " << machine.kernel << ", eSpeak NG "
    << (raw.version.empty() ? "?" : raw.version) << ", build " << AVSPEECH_BENCH_BUILD_TYPE << "\n";
  o << "load average before: " << load_before << ", after: " << load_after << "\n\n";

  o << "1. Synthesis speed: paragraph of " << words << " words, " << fmt(rf.audio_s, 1) << " s of audio, voice "
    << (raw.voice.empty() ? "?" : raw.voice) << ", 175 wpm, " << config.buffer_ms << " ms chunks\n";
  o << "   " << config.rtf_processes << " processes per side, alternating, all on CPU " << config.cpu
    << "; each: 1 warm-up sentence, then " << config.rtf_calls << " paragraph calls; median (min-max) of "
    << rf.rtf_cpu.n << " / " << ef.rtf_cpu.n << " calls\n";
  o << "   per-CPU check, raw CPU ms for one paragraph call:";
  for (const auto& [cpu, ms] : cpu_speed) o << "  CPU " << cpu << ": " << fmt(ms, 1);
  o << "\n";
  o << "   " << pad("", 40) << pad("audio s/CPU s", 22) << pad("audio s/wall s", 22) << "CPU ms/call\n";
  o << "   " << pad("libespeak-ng direct (counts samples)", 40) << pad(range(rf.rtf_cpu, 0), 22)
    << pad(range(rf.rtf_wall, 0), 22) << range(rf.cpu_ms, 1) << "\n";
  o << "   " << pad("  + its per-call voice/parameter setup", 40) << pad(range(rf.rtf_cpu_with_setup, 0), 22)
    << pad(range(rf.rtf_wall_with_setup, 0), 22) << "setup " << range(rf.setup_cpu_ms, 2) << "\n";
  o << "   " << pad("SpeechEngine (thread, timeline, count)", 40) << pad(range(ef.rtf_cpu, 0), 22)
    << pad(range(ef.rtf_wall, 0), 22) << range(ef.cpu_ms, 1) << "\n";
  o << "   " << pad("  the same without its prosody track", 40) << pad(range(bf.rtf_cpu, 0), 22)
    << pad(range(bf.rtf_wall, 0), 22) << range(bf.cpu_ms, 1) << "\n";
  o << "   engine overhead (medians): CPU " << (overhead_cpu >= 0 ? "+" : "") << fmt(overhead_cpu, 1)
    << " %, wall " << (overhead_wall >= 0 ? "+" : "") << fmt(overhead_wall, 1) << " %   target <= "
    << fmt(kOverheadTargetPercent, 0) << " % (CPU): " << (overhead_cpu <= kOverheadTargetPercent ? "met" : "MISSED")
    << "\n";
  const auto signed_pct = [](double v) { return (v >= 0 ? "+" : "") + fmt(v, 1) + " %"; };
  o << "   without the prosody track: CPU " << signed_pct(bare_overhead_cpu) << "; the prosody track (aubio's pitch"
    << " detection, 100 frames a second) costs " << fmt(prosody_core_percent, 3) << " % of a core while speaking\n";
  o << "   CPU overhead, other views: median of process pairs " << signed_pct(overhead_paired)
    << "; fastest call of each side " << signed_pct(overhead_best) << "; against raw + its voice setup "
    << signed_pct(overhead_vs_setup) << "\n";
  o << "   same samples on both sides: " << (same_audio ? "yes" : "NO") << " (" << audio_detail << ")\n";
  if (raw.failed_processes + engine.failed_processes + bare.failed_processes > 0)
    o << "   failed processes: raw " << raw.failed_processes << ", engine " << engine.failed_processes
      << ", engine without prosody " << bare.failed_processes << "\n";
  o << "\n";

  o << "2. Latency, SpeechEngine::submit -> first sample; " << config.requests << " requests per text after "
    << config.warmup_requests << " warm-up ones\n";
  o << "   sink: " << (latency.sink.empty() ? "?" : latency.sink) << "\n";
  o << "   " << pad("ms", 48) << pad("p50", 10) << pad("p99", 10) << pad("min", 10) << "max\n";
  const auto row = [&](const std::string& label, const std::vector<double>& v) {
    const Summary s = summarize(v);
    o << "   " << pad(label, 48) << pad(fmt(s.p50, 3), 10) << pad(fmt(s.p99, 3), 10) << pad(fmt(s.min, 3), 10)
      << fmt(s.max, 3) << "\n";
  };
  const std::pair<const char*, std::string> case_names[] = {
      {"sentence", "\"" + sentence_text() + "\""},
      {"long", std::to_string(long_words) + " words, " + std::to_string(long_value.size()) + " bytes"}};
  for (const auto& [key, label] : case_names) {
    const auto it = latency.cases.find(key);
    if (it == latency.cases.end()) {
      o << "   " << label << ": no data\n";
      continue;
    }
    const LatencyCase& c = it->second;
    o << "   " << label << (c.missed ? "  (" + std::to_string(c.missed) + " requests missed)" : "") << "\n";
    row("  submit() returns", c.submit_ms);
    row("  engine thread starts it (on_started)", c.started_ms);
    row("  (a) first sample handed to the sink", c.handed_ms);
    row("      (a) without the prosody track", bare_latency.cases[key].handed_ms);
    row("  (b) first sample at virtual DAC - latency", c.dac_ms);
    row("      raw 'started' anchor - request", c.dac_raw_ms);
    row("      (b) + period: the sink's pull (approx.)", c.pulled_ms);
    if (std::string(key) == "long") row("  cancel() -> synthesis finished", c.cancel_ms);
    if (!c.warm.empty())
      o << "     first (cold) request: (a) " << fmt(c.warm.front()[0], 3) << ", raw anchor "
        << fmt(c.warm.front()[1], 3) << "\n";
  }
  const Summary sentence_handed = summarize(latency.cases["sentence"].handed_ms);
  const Summary long_handed = summarize(latency.cases["long"].handed_ms);
  o << "   target (a) p50 <= " << fmt(kLatencyTargetMs, 0) << " ms: sentence "
    << (sentence_handed.n && sentence_handed.p50 <= kLatencyTargetMs ? "met" : "MISSED") << ", long "
    << (long_handed.n && long_handed.p50 <= kLatencyTargetMs ? "met" : "MISSED") << "\n";
  o << "   espeak-ng command, spawn -> first byte on stdout (" << cli.first_byte_ms.size() << " runs): " << cli.command
    << "\n";
  row("  first byte readable", cli.first_byte_ms);
  row("  process exited", cli.exit_ms);
  if (cli.failures) o << "   espeak-ng runs failed: " << cli.failures << "\n";
  o.flush();

  // ---- JSON
  if (!config.json_path.empty()) {
    JsonLine cfg;
    cfg.add("rtf_processes", config.rtf_processes)
        .add("rtf_calls", config.rtf_calls)
        .add("requests", config.requests)
        .add("warmup_requests", config.warmup_requests)
        .add("long_words", config.long_words)
        .add("cli_runs", config.cli_runs)
        .add("sink_latency_ms", config.sink_latency_ms)
        .add("sink_period_ms", config.sink_period_ms)
        .add("buffer_ms", config.buffer_ms)
        .add("rtf_cpu", config.cpu);
    std::string per_cpu;
    for (const auto& [cpu, ms] : cpu_speed)
      per_cpu += (per_cpu.empty() ? "" : ",") + JsonLine().add("cpu", cpu).add("raw_cpu_ms_per_call", ms).str();
    JsonLine rtf;
    rtf.add("paragraph_words", static_cast<std::uint64_t>(words))
        .add_raw("per_cpu_check", "[" + per_cpu + "]")
        .add("audio_s", rf.audio_s)
        .add("voice", raw.voice)
        .add_raw("raw", side_json(rf))
        .add_raw("raw_with_setup", JsonLine()
                                       .add_raw("audio_s_per_cpu_s", summary_json(rf.rtf_cpu_with_setup))
                                       .add_raw("audio_s_per_wall_s", summary_json(rf.rtf_wall_with_setup))
                                       .add_raw("setup_cpu_ms", summary_json(rf.setup_cpu_ms))
                                       .str())
        .add_raw("engine", side_json(ef))
        .add_raw("engine_without_prosody", side_json(bf))
        .add("overhead_cpu_without_prosody_percent", bare_overhead_cpu)
        .add("prosody_core_percent", prosody_core_percent)
        .add("overhead_cpu_percent", overhead_cpu)
        .add("overhead_wall_percent", overhead_wall)
        .add("overhead_cpu_vs_raw_with_setup_percent", overhead_vs_setup)
        .add("overhead_cpu_paired_median_percent", overhead_paired)
        .add("overhead_cpu_fastest_call_percent", overhead_best)
        .add("target_overhead_percent", kOverheadTargetPercent)
        .add("target_met", overhead_cpu <= kOverheadTargetPercent)
        .add("identical_sample_counts", same_audio)
        .add("sample_counts", audio_detail);
    JsonLine lat;
    lat.add("sink", latency.sink).add("target_p50_ms", kLatencyTargetMs).add("failures", latency.failures);
    for (const auto& [key, label] : case_names) {
      LatencyCase& c = latency.cases[key];
      JsonLine j;
      j.add("text", label)
          .add("missed", c.missed)
          .add_raw("submit_ms", summary_json(summarize(c.submit_ms)))
          .add_raw("on_started_ms", summary_json(summarize(c.started_ms)))
          .add_raw("first_sample_to_sink_ms", summary_json(summarize(c.handed_ms)))
          .add_raw("first_sample_at_dac_minus_latency_ms", summary_json(summarize(c.dac_ms)))
          .add_raw("started_anchor_raw_ms", summary_json(summarize(c.dac_raw_ms)))
          .add_raw("sink_pull_estimate_ms", summary_json(summarize(c.pulled_ms)));
      if (std::string(key) == "long") j.add_raw("cancel_to_finished_ms", summary_json(summarize(c.cancel_ms)));
      if (!c.warm.empty())
        j.add("cold_first_sample_to_sink_ms", c.warm.front()[0]).add("cold_started_anchor_raw_ms", c.warm.front()[1]);
      const Summary s = summarize(c.handed_ms);
      j.add("target_met", s.n > 0 && s.p50 <= kLatencyTargetMs);
      j.add_raw("first_sample_to_sink_without_prosody_ms", summary_json(summarize(bare_latency.cases[key].handed_ms)));
      lat.add_raw(key, j.str());
    }
    lat.add_raw("espeak_ng_command", JsonLine()
                                         .add("command", cli.command)
                                         .add("failures", cli.failures)
                                         .add("wav_bytes", static_cast<std::uint64_t>(cli.bytes))
                                         .add_raw("first_byte_ms", summary_json(summarize(cli.first_byte_ms)))
                                         .add_raw("exit_ms", summary_json(summarize(cli.exit_ms)))
                                         .str());
    const std::string json = JsonLine()
                                 .add("date", machine.date)
                                 .add_raw("machine", JsonLine()
                                                         .add("nproc", static_cast<std::int64_t>(machine.nproc))
                                                         .add("cpu_model", machine.cpu_model)
                                                         .add("kernel", machine.kernel)
                                                         .add("espeak_ng", raw.version)
                                                         .add("build_type", AVSPEECH_BENCH_BUILD_TYPE)
                                                         .add("load_average_before", load_before)
                                                         .add("load_average_after", load_after)
                                                         .str())
                                 .add_raw("config", cfg.str())
                                 .add_raw("rtf", rtf.str())
                                 .add_raw("latency", lat.str())
                                 .str();
    std::ofstream out(config.json_path);
    out << json << "\n";
    if (!out) {
      std::cerr << "avspeech_bench: cannot write " << config.json_path << "\n";
      return 1;
    }
    std::cerr << "avspeech_bench: wrote " << config.json_path << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace avspeech::bench

int main(int argc, char** argv) {
  using namespace avspeech::bench;
  signal(SIGPIPE, SIG_IGN);
  Config config;
  std::string mode;
  const std::string error = parse_args(std::vector<std::string>(argv + 1, argv + argc), config, mode);
  if (error == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (!error.empty()) {
    std::cerr << "avspeech_bench: " << error << "\n" << kUsage;
    return 2;
  }
  try {
    if (mode.empty()) return run_all(config);
    if (mode == "raw-rtf") return run_raw_rtf(config);
    if (mode == "engine-rtf") return run_engine_rtf(config, true);
    if (mode == "engine-rtf-no-prosody") return run_engine_rtf(config, false);
    if (mode == "latency") return run_latency(config, true);
    if (mode == "latency-no-prosody") return run_latency(config, false);
    std::cerr << "avspeech_bench: unknown mode " << mode << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "avspeech_bench: " << e.what() << "\n";
    return 1;
  }
}
