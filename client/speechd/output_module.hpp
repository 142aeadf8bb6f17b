#pragma once
// The module itself: speech-dispatcher's commands in, avspeechd's requests out, and back
// the replies and the events speech-dispatcher waits for, each when avspeechd says it
// happened at the DAC: BEGIN when the first sample is heard, an index mark when its place is
// heard, END when the last sample has been heard, STOP or PAUSE when the rest was dropped.
//
// One message at a time, as speech-dispatcher sends them. avspeechd is a control
// connection (with the token) that reconnects by itself; a message that arrives while it
// is away waits for it up to answer_timeout, the link trying every 200 ms meanwhile (not
// after the seconds its backoff has grown to). PAUSE stops at the next index mark
// speech-dispatcher placed ("__spd_..."), so that it can resume the message from there;
// STOP stops at once. Everything runs on the io_context's thread.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/net/async_connection.hpp"
#include "client/speechd/module_options.hpp"
#include "client/speechd/module_protocol.hpp"
#include "client/speechd/voice_settings.hpp"
#include "common/log.hpp"

namespace avspeech::speechd {

class OutputModule : AsyncLink::Listener {
 public:
  // `write`: text for speech-dispatcher (the module's standard output), in order. `quit`:
  // speech-dispatcher said QUIT (answered already) or the module cannot go on.
  using Write = std::function<void(std::string_view)>;
  OutputModule(boost::asio::io_context& io, const ModuleOptions& options, Write write, std::function<void()> quit,
               Logger& log);
  ~OutputModule() override;

  // Connects to avspeechd (and keeps reconnecting).
  void start();
  // One line from speech-dispatcher, without its LF.
  void on_line(std::string_view line);
  // speech-dispatcher closed the module's input: an utterance still playing is stopped.
  void on_input_closed();

 private:
  enum class State {
    idle,
    waiting,   // a message waits for avspeechd to be there
    asking,    // its Speak is out, its answer not in yet
    speaking,  // accepted: its events come as they are heard
  };

  void handle(InitCommand);
  void handle(SpeakCommand message);
  void handle(StopCommand);
  void handle(PauseCommand);
  void handle(SetCommand set);
  void handle(AudioCommand audio);
  void handle(LogLevelCommand level);
  void handle(const ListVoicesCommand& list);
  void handle(const DebugCommand& debug);
  void handle(QuitCommand);
  void handle(const UnknownCommand& unknown);

  void send_speak();
  void hurry_link();
  void answer_init();
  void cannot_speak(const std::string& why);
  void request_stop();
  void finish(std::string_view event);  // the message is over: its last event, then idle
  void on_event(const v1::UtteranceEvent& e);
  void begin_if_needed();

  // AsyncLink::Listener
  void on_welcome(const v1::Welcome& welcome) override;
  void on_refused(const v1::Error& error) override;
  void on_message(const v1::Envelope& message) override;
  void on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds> retry_in) override;

  const ModuleOptions& options_;
  Write write_;
  std::function<void()> quit_;
  Logger& log_;
  CommandReader reader_;
  VoiceSettings settings_;
  AsyncConnection link_;
  boost::asio::steady_timer deadline_;  // for the INIT or a message waiting on avspeechd
  boost::asio::steady_timer hurry_timer_;  // while a message waits, the link tries often

  std::vector<v1::Voice> voices_;       // avspeechd's, as it last listed them
  std::uint64_t voices_request_ = 0;
  bool init_pending_ = false;           // INIT waits for the voices (or the deadline)

  State state_ = State::idle;
  SpeakCommand message_;                // the one waiting or asked for
  std::uint64_t speak_request_ = 0;
  std::uint64_t utterance_ = 0;
  bool began_ = false;
  bool stop_wanted_ = false;            // STOP came before avspeechd named the utterance
  bool pause_wanted_ = false;           // PAUSE: stop at the next "__spd_" mark
  bool pausing_ = false;                // that stop is out: its CANCELLED is a PAUSE
};

}  // namespace avspeech::speechd
