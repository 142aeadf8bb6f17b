// avspeech_many_displays: starts avspeechd, connects N light displays (default 1,000; on TCP,
// and optionally some on its WebSocket listener) and a control connection to it, speaks a
// few utterances, and reports how soon every display had each utterance's first timeline
// chunk, how good their clock estimates were, and the server's CPU and peak memory, against
// the targets of issue 5.
#include <fstream>
#include <iostream>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/co_spawn.hpp>

#include "bench/many_displays/bench_options.hpp"
#include "bench/many_displays/daemon_process.hpp"
#include "bench/many_displays/figures.hpp"
#include "bench/many_displays/process_stats.hpp"
#include "bench/many_displays/run_benchmark.hpp"

int main(int argc, char** argv) {
  using namespace avspeech::many_displays;
  BenchOptions options;
  int status = 0;
  if (!parse_bench_options(argc, argv, options, status)) return status;
  std::optional<DaemonProcess> daemon;
  try {
    const std::vector<std::string> texts = read_texts(options.texts);
    // Each side holds one socket per display, plus a few dozen other files.
    const auto sockets = static_cast<std::uint64_t>(options.displays + options.websocket_displays) + 256;
    raise_open_file_limit(sockets);
    // The web listener on a port the OS chooses when there are WebSocket displays, else none
    // (so that another avspeechd on its default port does not matter).
    std::vector<std::string> arguments = {"--output", "virtual", "--log-level", options.daemon_log_level,
                                          "--web-listen", options.websocket_displays > 0 ? "127.0.0.1:0" : "none"};
    if (sockets > 4096) arguments.insert(arguments.end(), {"--max-connections", std::to_string(sockets)});
    daemon.emplace(options.daemon, arguments);

    boost::asio::io_context io;
    Benchmark benchmark(io, options, texts, *daemon);
    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](boost::system::error_code ec, int signal) {
      if (!ec) benchmark.abort(std::string("interrupted by ") + (signal == SIGINT ? "SIGINT" : "SIGTERM"));
    });
    std::exception_ptr failure;
    std::optional<RunFigures> figures;
    boost::asio::co_spawn(io, benchmark.run(), [&](std::exception_ptr e, RunFigures f) {
      signals.cancel();
      benchmark.close();  // whatever happened, let the io_context run out of work
      if (!e) {
        figures = std::move(f);
        return;
      }
      try {
        std::rethrow_exception(e);
      } catch (const std::exception& x) {
        failure = std::make_exception_ptr(std::runtime_error(benchmark.explain(x.what())));
      }
    });
    io.run();
    if (failure) std::rethrow_exception(failure);

    figures->daemon_exit = daemon->stop();
    print_report(*figures, std::cout);
    if (!options.json_path.empty()) {
      std::ofstream json(options.json_path);
      json << report_json(*figures) << "\n";
      if (!json) throw std::runtime_error("cannot write " + options.json_path);
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "avspeech_many_displays: " << e.what() << "\n";
    if (daemon) {
      const bool was_running = daemon->running();
      const std::string exit = daemon->stop();
      std::cerr << "avspeechd " << (was_running ? "stopped: " : "had ") << exit << "; the end of its log:\n"
                << daemon->log_tail(1500) << "\n";
    }
    return 1;
  }
}
