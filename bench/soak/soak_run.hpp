#pragma once
// The soak itself: N light displays that stay, displays that keep reconnecting, a control
// client speaking one sentence after another, and the hostile mix, for a set time, while
// the server's resident memory, open descriptors and CPU are sampled.
#include <chrono>
#include <cstdint>
#include <list>
#include <memory>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/awaitable.hpp>

#include "bench/many_displays/control_link.hpp"
#include "bench/many_displays/daemon_process.hpp"
#include "bench/many_displays/light_display.hpp"
#include "bench/soak/hostile_clients.hpp"

namespace avspeech::soak {

struct SoakOptions {
  int displays = 200;
  std::chrono::seconds duration{3600};
  std::chrono::milliseconds sample_interval{10000};
  std::chrono::milliseconds reconnect_interval{1000};  // a new reconnecting display this often
  std::chrono::milliseconds reconnect_stay{3000};      // each stays this long
  double hostile_rate = 1.0;                           // scales every hostile kind's rate
  std::string daemon = AVSPEECH_DAEMON_PATH;
  std::string texts = AVSPEECH_SOAK_TEXTS;
  std::string json_path, series_path;
};

struct Sample {
  double t_s = 0;
  std::int64_t rss_kb = 0;
  std::size_t descriptors = 0;
  double cpu_percent = 0;  // of one core, over the interval before the sample
  int displays_connected = 0;
};

struct SoakFigures {
  SoakOptions options;
  std::vector<Sample> samples;
  std::uint64_t utterances = 0, reconnections = 0, displays_lost = 0;
  std::string first_loss;
  HostileCounts hostile;
  std::string daemon_exit;
};

class Soak {
 public:
  Soak(boost::asio::io_context& io, SoakOptions options, std::vector<std::string> texts,
       many_displays::DaemonProcess& daemon);
  boost::asio::awaitable<SoakFigures> run();
  void close();

 private:
  boost::asio::awaitable<void> speak_forever();
  void reconnect_one();
  void sample(SoakFigures& f, double t_s, std::int64_t& last_cpu_ns, std::int64_t& last_wall_ns);

  boost::asio::io_context& io_;
  SoakOptions options_;
  std::vector<std::string> texts_;
  many_displays::DaemonProcess& daemon_;
  many_displays::ControlLink control_;
  boost::asio::ip::tcp::endpoint server_;
  std::vector<char> read_buffer_;
  std::vector<std::unique_ptr<many_displays::LightDisplay>> displays_;
  // Reconnecting displays: the live one and the closed ones, kept a while for their handlers.
  struct Visitor {
    std::unique_ptr<many_displays::LightDisplay> display;
    std::chrono::steady_clock::time_point leave;
  };
  std::list<Visitor> visitors_;
  std::unique_ptr<HostileClients> hostile_;
  std::uint64_t utterances_ = 0, reconnections_ = 0;
  bool closed_ = false;
};

}  // namespace avspeech::soak
