#pragma once
// One run: the displays connect and get their clock estimates, the control connection
// speaks the utterances one after another, and the figures are gathered. Everything runs
// as one coroutine on the caller's io_context, next to the displays' own handlers.
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/awaitable.hpp>

#include "bench/many_displays/bench_options.hpp"
#include "bench/many_displays/control_link.hpp"
#include "bench/many_displays/daemon_process.hpp"
#include "bench/many_displays/figures.hpp"
#include "bench/many_displays/light_display.hpp"
#include "bench/many_displays/packet_tap.hpp"

namespace avspeech::many_displays {

class Benchmark {
 public:
  Benchmark(boost::asio::io_context& io, BenchOptions options, std::vector<std::string> texts, DaemonProcess& daemon);

  // Throws with the reason when the server dies, displays cannot connect, or abort() is called.
  boost::asio::awaitable<RunFigures> run();
  // Ends the run at its next step (a signal); `run` then throws `why`.
  void abort(const std::string& why);
  // Closes every connection, so that the io_context runs out of work.
  void close();
  // Why the run ended early, said plainly: the daemon's death or the abort, if either
  // happened, rather than the lost connection they caused.
  std::string explain(const std::string& what);

 private:
  boost::asio::awaitable<void> sleep_until(std::chrono::steady_clock::time_point t);
  boost::asio::awaitable<void> sleep_for(std::chrono::nanoseconds d) {
    return sleep_until(std::chrono::steady_clock::now() + d);
  }
  void check();  // throws if the daemon died or the run was aborted
  struct Listeners {
    boost::asio::ip::tcp::endpoint tcp, web;  // web: only when there are WebSocket displays
  };
  boost::asio::awaitable<Listeners> wait_for_daemon();
  boost::asio::awaitable<void> connect_displays(const Listeners& server);
  boost::asio::awaitable<void> wait_until_ready();
  boost::asio::awaitable<void> speak(std::size_t index, RunFigures& figures);
  // The figures of the displays on `transport`.
  static TransportFigures& of(RunFigures& figures, Transport transport);
  void read_clocks(RunFigures& figures) const;
  bool every_tcp_display_has(UtteranceId utterance) const;
  struct Spoken;
  // Ends the capture window of `s` and finds, for each TCP display, the segment that
  // carried the utterance's first chunk.
  void take_capture(Spoken& s);
  void gather_arrivals(RunFigures& figures) const;
  std::int64_t server_cpu_ns();

  boost::asio::io_context& io_;
  BenchOptions options_;
  std::vector<std::string> texts_;
  DaemonProcess& daemon_;
  std::string abort_reason_;
  ControlLink control_;
  std::vector<char> read_buffer_;  // shared: a display uses it only within its own handler
  std::vector<std::unique_ptr<LightDisplay>> displays_;

  struct Spoken {
    UtteranceId id = 0;
    std::string text;
    std::int64_t speak_sent_ns = 0;
    std::int64_t started_ns = 0, finished_ns = 0;  // the events' DAC times
    // Per display (as displays_), when the segment with its first chunk left; 0: not seen.
    // Empty without a capture.
    std::vector<std::int64_t> first_chunk_sent_ns;
  };
  std::vector<Spoken> spoken_;
  std::unique_ptr<PacketTap> tap_;  // none: --packet-tap false, or no CAP_NET_RAW
  unsigned tap_dropped_ = 0;
  std::unordered_map<std::uint16_t, std::size_t> display_on_port_;  // the TCP displays' local ports
};

}  // namespace avspeech::many_displays
