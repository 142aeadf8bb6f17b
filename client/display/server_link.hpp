#pragma once
// The display's link to avspeechd: its own network thread, running an AsyncConnection
// (client/net/: hello as a display, the clock exchange at the estimator's cadence with
// kernel receive stamps and a warm-up, reconnection with backoff and jitter) whose news goes
// into the SpeechState. In calibration mode with the control token it also keeps
// calibration clicks coming: a new Calibrate request whenever the previous clicks have been
// heard.
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/display/speech_state.hpp"
#include "client/net/async_connection.hpp"
#include "common/log.hpp"

namespace avspeech {

class ServerLink : AsyncConnection::Listener {
 public:
  struct Options {
    std::string server = "127.0.0.1:5710";
    std::string token;
    std::string name = "avspeech-display";
    std::chrono::milliseconds first_retry{250};
    std::chrono::milliseconds max_retry{5000};
    // Ask for calibration clicks (needs the control token); 0 clicks = do not ask.
    std::uint32_t calibration_clicks = 0;
    std::chrono::milliseconds calibration_interval{1000};
  };

  ServerLink(Options options, SpeechState& state, Logger& log);
  ~ServerLink();  // stops the thread
  ServerLink(const ServerLink&) = delete;
  ServerLink& operator=(const ServerLink&) = delete;

 private:
  // AsyncConnection::Listener, on the network thread.
  void on_connecting() override;
  void on_welcome(const v1::Welcome& welcome) override;
  void on_refused(const v1::Error& error) override;
  void on_clock_sample(const ClockSample& sample) override { state_.add_clock_sample(sample); }
  std::chrono::nanoseconds next_clock_interval() override { return state_.next_clock_interval(); }
  void on_message(const v1::Envelope& message) override;
  void on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds> retry_in) override;

  void request_calibration();
  void on_calibration_answer(const v1::Envelope& message);
  void on_calibration_anchor(const v1::AudioAnchor& anchor);

  Options options_;
  SpeechState& state_;
  Logger& log_;
  boost::asio::io_context io_;
  AsyncConnection connection_;
  boost::asio::steady_timer calibration_timer_;
  std::uint64_t calibration_request_ = 0;    // the Calibrate awaiting its answer
  std::uint64_t calibration_utterance_ = 0;  // the clicks queued or playing
  std::uint64_t welcomes_ = 0;               // a timer of an earlier connection ignores itself
  bool calibration_refused_ = false;
  std::thread thread_;
};

}  // namespace avspeech
