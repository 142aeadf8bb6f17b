// avspeech clock: estimates avspeechd's clock from here, as a display does (the same
// ProtocolClient exchange: t1 at the write, t4 the kernel's receive stamp, a warm-up before
// each; the estimator's cadence), and prints the estimate: the offset (server - local), its
// error bound, the round trip and the drift.
#include <iostream>
#include <thread>

#include "client/cli/commands.hpp"
#include "client/cli/local_speech.hpp"
#include "client/net/server_connection.hpp"
#include "common/json_line.hpp"
#include "common/time.hpp"

namespace po = boost::program_options;

namespace avspeech::cli {

int clock_command(const std::vector<std::string>& args) {
  std::string server = "127.0.0.1:5710", token;
  int samples = 16;
  po::options_description options("clock options");
  options.add_options()
      ("server", po::value(&server)->default_value(server), "avspeechd address HOST:PORT")
      ("token", po::value(&token), "access token, if the server wants one from displays")
      ("samples", po::value(&samples)->default_value(16), "clock exchanges to make (a burst, then one a second)");
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech clock [--server HOST:PORT] [--samples N]", options, {}, status))
    return status;
  ServerConnection::Options o;
  o.role = v1::ROLE_DISPLAY;
  o.name = "avspeech clock";
  o.token = token;
  ServerConnection connection(server, o);
  ClockEstimator estimator;
  int lost = 0;
  for (int i = 0; i < samples; ++i) {
    if (const auto sample = connection.exchange_clock(std::chrono::seconds(2))) estimator.add(*sample);
    else ++lost;
    if (i + 1 < samples) std::this_thread::sleep_for(estimator.next_interval());
  }
  if (!estimator.ready()) {
    std::cerr << "avspeech clock: no clock replies from " << server << "\n";
    return 1;
  }
  const std::int64_t now = to_ns(local_now());
  std::cout << JsonLine()
                   .add("local_ns", now)
                   .add("server_ns", estimator.to_server(now))
                   .add("offset_ns", estimator.to_server(now) - now)
                   .add("error_bound_ns", estimator.error_bound(now))
                   .add("min_round_trip_ns", estimator.min_delay_ns())
                   .add("drift_ppm", estimator.drift_ppm())
                   .add("samples", static_cast<std::int64_t>(estimator.sample_count()))
                   .add("lost", lost)
                   .str()
            << std::endl;
  return 0;
}

}  // namespace avspeech::cli
