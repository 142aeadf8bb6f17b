#pragma once
// The display's link to avspeechd: its own network thread, running a JsonLinesConnection
// (client/net/: the protocol's JSON lines with kernel receive stamps, reconnection with
// backoff and jitter) that hands every message to the display engine in the SpeechState and
// writes what the engine has to send (its hello as a display, the clock exchange at the
// estimator's cadence with a warm-up). In calibration mode with the control token it also
// keeps calibration clicks coming: a new Calibrate request whenever the previous clicks have
// been heard.
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/display/speech_state.hpp"
#include "client/net/json_lines_connection.hpp"
#include "common/log.hpp"

namespace avspeech {

class ServerLink : JsonLinesConnection::Host {
 public:
  struct Options {
    std::string server = "127.0.0.1:5710";
    std::string token;  // (said in the engine's hello: the engine config's token)
    std::string name = "avspeech-display";
    RetryPolicy retry;
    // Ask for calibration clicks (needs the control token); 0 clicks = do not ask.
    std::uint32_t calibration_clicks = 0;
    std::chrono::milliseconds calibration_interval{1000};
  };

  ServerLink(Options options, SpeechState& state, Logger& log);
  ~ServerLink();  // stops the thread
  ServerLink(const ServerLink&) = delete;
  ServerLink& operator=(const ServerLink&) = delete;

 private:
  // JsonLinesConnection::Host, on the network thread.
  void on_connecting() override;
  void on_open(std::int64_t now_ns) override { state_.connected(now_ns); }
  bool on_message(std::string_view message, std::int64_t received_ns) override;
  std::optional<std::string> take_message(std::int64_t now_ns) override { return state_.take_outgoing(now_ns); }
  std::int64_t next_wake_ns() override { return state_.next_wake_ns(); }
  void on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds> retry_in) override;

  void handle_event(const engine::Json& event);
  void on_event(const engine::Json& event);
  void request_calibration();
  void on_calibration_answer(const engine::Json& message);
  void on_calibration_anchor(const engine::Json& anchor);

  Options options_;
  SpeechState& state_;
  Logger& log_;
  boost::asio::io_context io_;
  JsonLinesConnection connection_;
  boost::asio::steady_timer calibration_timer_;
  std::uint64_t calibration_request_ = 0;    // the Calibrate awaiting its answer
  std::uint64_t calibration_utterance_ = 0;  // the clicks queued or playing
  std::uint64_t welcomes_ = 0;               // a timer of an earlier connection ignores itself
  bool calibration_refused_ = false;
  std::thread thread_;
};

// The engine config for a display of these options (its role, name and token).
engine::EngineConfig display_engine_config(const ServerLink::Options& options, std::string motion, bool still = false);

}  // namespace avspeech
