#pragma once
// The display's connection to avspeechd, on its own network thread: connects, says hello
// as a display, keeps the clock estimate fed (a burst, then periodically), passes every
// message on to the SpeechState, and reconnects with backoff when the server goes away.
// In calibration mode with the control token it also keeps calibration clicks coming: a
// new Calibrate request whenever the previous clicks have been heard.
#include <atomic>
#include <memory>
#include <random>
#include <string>
#include <thread>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/display/speech_state.hpp"
#include "common/framing.hpp"
#include "common/log.hpp"

namespace avspeech {

class ServerLink {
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
  void connect();
  void on_connected();
  void read();
  void send_clock_request();
  void request_calibration();
  void on_calibration_answer(const v1::Envelope& message);
  void on_calibration_anchor(const v1::AudioAnchor& anchor);
  void write(std::string frame);
  void fail(const std::string& why);

  Options options_;
  SpeechState& state_;
  Logger& log_;
  boost::asio::io_context io_;
  boost::asio::ip::tcp::resolver resolver_;
  std::unique_ptr<boost::asio::ip::tcp::socket> socket_;
  boost::asio::steady_timer clock_timer_;
  boost::asio::steady_timer retry_timer_;
  FrameDecoder decoder_{64 << 20};
  std::array<char, 65536> buffer_{};
  std::deque<std::string> outgoing_;
  bool welcomed_ = false;
  std::chrono::milliseconds retry_;
  std::mt19937 jitter_{std::random_device{}()};
  std::uint64_t generation_ = 0;  // handlers of an old connection ignore themselves
  boost::asio::steady_timer calibration_timer_;
  std::uint64_t next_request_id_ = 1;
  std::uint64_t calibration_request_ = 0;    // the Calibrate awaiting its answer
  std::uint64_t calibration_utterance_ = 0;  // the clicks queued or playing
  bool calibration_refused_ = false;
  std::thread thread_;
};

}  // namespace avspeech
