// avspeech_soak: starts avspeechd and keeps it busy for --minutes with --displays light
// displays, reconnecting displays, a control client speaking without a pause and a hostile
// mix, sampling its resident memory, descriptors and CPU; then says whether anything grew:
// the median of the last fifth of the run against that of 10-30 % into it (after start-up).
#include <algorithm>
#include <fstream>
#include <iostream>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/co_spawn.hpp>
#include <boost/program_options.hpp>

#include "bench/many_displays/bench_options.hpp"
#include "bench/many_displays/process_stats.hpp"
#include "bench/soak/soak_run.hpp"
#include "common/json_line.hpp"

namespace {

using namespace avspeech;
using namespace avspeech::soak;

struct Growth {
  double rss_base_kb = 0, rss_end_kb = 0, fds_base = 0, fds_end = 0, cpu_base = 0, cpu_end = 0;
  bool grew = false;
  std::string verdict;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

Growth judge(const SoakFigures& f) {
  Growth g;
  const double total = f.samples.empty() ? 0 : f.samples.back().t_s;
  std::vector<double> rb, re, fb, fe, cb, ce;
  for (const Sample& s : f.samples) {
    const bool base = s.t_s >= 0.1 * total && s.t_s <= 0.3 * total, end = s.t_s >= 0.8 * total;
    if (base) rb.push_back(static_cast<double>(s.rss_kb)), fb.push_back(static_cast<double>(s.descriptors)),
        cb.push_back(s.cpu_percent);
    if (end) re.push_back(static_cast<double>(s.rss_kb)), fe.push_back(static_cast<double>(s.descriptors)),
        ce.push_back(s.cpu_percent);
  }
  g.rss_base_kb = median(rb), g.rss_end_kb = median(re), g.fds_base = median(fb), g.fds_end = median(fe);
  g.cpu_base = median(cb), g.cpu_end = median(ce);
  // Allowances: 10 % + 2 MiB of memory (allocator noise, the log's buffers), 16 descriptors
  // (the hostile mix's connections come and go), CPU twice the base + 2 points.
  const bool rss = g.rss_end_kb > g.rss_base_kb * 1.10 + 2048;
  const bool fds = g.fds_end > g.fds_base + 16;
  const bool cpu = g.cpu_end > g.cpu_base * 2 + 2;
  g.grew = rss || fds || cpu;
  g.verdict = g.grew ? std::string("grew:") + (rss ? " memory" : "") + (fds ? " descriptors" : "") + (cpu ? " cpu" : "")
                     : "nothing grew";
  return g;
}

bool parse(int argc, char** argv, SoakOptions& o, int& status) {
  namespace po = boost::program_options;
  double minutes = 60, sample_s = 10;
  po::options_description d("avspeech_soak options");
  d.add_options()("help,h", "show this help")
      ("displays", po::value(&o.displays)->default_value(o.displays), "light displays connected throughout")
      ("minutes", po::value(&minutes)->default_value(minutes), "how long to run")
      ("sample-s", po::value(&sample_s)->default_value(sample_s), "seconds between samples")
      ("hostile-rate", po::value(&o.hostile_rate)->default_value(o.hostile_rate), "scales the hostile mix's rates")
      ("daemon", po::value(&o.daemon)->default_value(o.daemon), "avspeechd to run")
      ("json", po::value(&o.json_path), "write the figures here")
      ("series", po::value(&o.series_path), "write the samples here (t_s rss_mb descriptors cpu_percent displays)");
  try {
    po::variables_map vm;
    po::store(po::parse_command_line(argc, argv, d), vm);
    po::notify(vm);
    if (vm.count("help")) {
      std::cout << d << "\n";
      status = 0;
      return false;
    }
    if (minutes <= 0 || sample_s <= 0 || o.displays < 0 || o.hostile_rate <= 0) throw po::error("values must be positive");
  } catch (const po::error& e) {
    std::cerr << "avspeech_soak: " << e.what() << "\n" << d << "\n";
    status = 2;
    return false;
  }
  o.duration = std::chrono::seconds(static_cast<std::int64_t>(minutes * 60));
  o.sample_interval = std::chrono::milliseconds(static_cast<std::int64_t>(sample_s * 1000));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  SoakOptions options;
  int status = 0;
  if (!parse(argc, argv, options, status)) return status;
  try {
    const auto texts = many_displays::read_texts(options.texts);
    many_displays::raise_open_file_limit(static_cast<std::uint64_t>(options.displays) + 1024);
    many_displays::DaemonProcess daemon(options.daemon, {"--output", "virtual", "--log-level", "warning", "--token",
                                                         "soak-token", "--max-queue-kb", "1024"});
    boost::asio::io_context io;
    Soak soak(io, options, texts, daemon);
    std::exception_ptr failure;
    std::optional<SoakFigures> figures;
    boost::asio::co_spawn(io, soak.run(), [&](std::exception_ptr e, SoakFigures f) {
      soak.close();
      if (e) failure = e;
      else figures = std::move(f);
      io.stop();  // the hostile connections' timers need not run out
    });
    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](boost::system::error_code ec, int) {
      if (!ec) soak.close(), io.stop();
    });
    io.run();
    if (failure) std::rethrow_exception(failure);
    if (!figures) throw std::runtime_error("the soak did not finish");
    figures->daemon_exit = daemon.stop();
    const Growth g = judge(*figures);
    std::cout << "soak: " << options.displays << " displays, " << figures->samples.back().t_s / 60 << " min, "
              << figures->utterances << " utterances, " << figures->reconnections << " reconnections, "
              << figures->displays_lost << " displays lost\n"
              << "  rss " << g.rss_base_kb / 1024 << " -> " << g.rss_end_kb / 1024 << " MiB, descriptors " << g.fds_base
              << " -> " << g.fds_end << ", cpu " << g.cpu_base << " -> " << g.cpu_end << " % of a core: " << g.verdict
              << "\n  avspeechd " << figures->daemon_exit << "\n";
    if (!options.series_path.empty()) {
      std::ofstream out(options.series_path);
      out << "# t_s rss_mb descriptors cpu_percent displays_connected\n";
      for (const Sample& s : figures->samples)
        out << s.t_s << " " << static_cast<double>(s.rss_kb) / 1024 << " " << s.descriptors << " " << s.cpu_percent << " "
            << s.displays_connected << "\n";
    }
    if (!options.json_path.empty()) {
      std::int64_t peak = 0;
      for (const Sample& s : figures->samples) peak = std::max(peak, s.rss_kb);
      const auto& h = figures->hostile;
      std::ofstream(options.json_path)
          << JsonLine()
                 .add("displays", options.displays)
                 .add("minutes", figures->samples.back().t_s / 60)
                 .add("samples", static_cast<std::int64_t>(figures->samples.size()))
                 .add("utterances", figures->utterances)
                 .add("reconnections", figures->reconnections)
                 .add("displays_lost", figures->displays_lost)
                 .add("first_loss", figures->first_loss)
                 .add("hostile_non_readers", h.non_readers)
                 .add("hostile_garbage", h.garbage)
                 .add("hostile_idle", h.idle)
                 .add("hostile_half_frames", h.half_frames)
                 .add("hostile_wrong_tokens", h.wrong_tokens)
                 .add("rss_base_mb", g.rss_base_kb / 1024)
                 .add("rss_end_mb", g.rss_end_kb / 1024)
                 .add("rss_peak_mb", static_cast<double>(peak) / 1024)
                 .add("descriptors_base", g.fds_base)
                 .add("descriptors_end", g.fds_end)
                 .add("cpu_base_percent", g.cpu_base)
                 .add("cpu_end_percent", g.cpu_end)
                 .add("grew", g.grew)
                 .add("verdict", g.verdict)
                 .add("daemon_exit", figures->daemon_exit)
                 .str()
          << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "avspeech_soak: " << e.what() << "\n";
    return 1;
  }
}
