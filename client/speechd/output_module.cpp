#include "client/speechd/output_module.hpp"

#include "common/utf8.hpp"

namespace avspeech::speechd {

namespace asio = boost::asio;

namespace {

// speech-dispatcher's own marks, where it can resume a paused message.
constexpr std::string_view kResumableMark = "__spd_";
// How often a message that waits for avspeechd has the link try again.
constexpr std::chrono::milliseconds kHurryEvery{200};

AsyncConnection::Options link_options(const ModuleOptions& o) {
  AsyncConnection::Options l;
  l.server = o.server;
  l.protocol.role = v1::ROLE_CONTROL;
  l.protocol.name = "sd_avspeech (speech-dispatcher)";
  l.protocol.token = o.token;
  l.retry = RetryPolicy{};
  return l;
}

}  // namespace

OutputModule::OutputModule(asio::io_context& io, const ModuleOptions& options, Write write, std::function<void()> quit,
                           Logger& log)
    : options_(options), write_(std::move(write)), quit_(std::move(quit)), log_(log),
      reader_(options.max_message_bytes), settings_(options_),
      link_(io, link_options(options), static_cast<AsyncLink::Listener&>(*this)), deadline_(io), hurry_timer_(io) {}

OutputModule::~OutputModule() { link_.close(); }

void OutputModule::start() { link_.start(); }

void OutputModule::on_line(std::string_view line) {
  CommandReader::Step step = reader_.line(line);
  if (step.reply) write_(*step.reply);
  if (step.command) std::visit([this](auto&& c) { handle(std::move(c)); }, std::move(*step.command));
}

void OutputModule::on_input_closed() {
  if (state_ == State::speaking) request_stop();
  link_.close();
  deadline_.cancel();
  hurry_timer_.cancel();
}

// --- speech-dispatcher's commands ---------------------------------------------------------

void OutputModule::handle(InitCommand) {
  // Answered once avspeechd's voices are known, so that speech-dispatcher, which asks for
  // them next, gets them; without avspeechd the module loads anyway and speaks once it is back.
  if (!voices_.empty()) return answer_init();
  init_pending_ = true;
  deadline_.expires_after(options_.answer_timeout);
  deadline_.async_wait([this](boost::system::error_code ec) {
    if (!ec && init_pending_) answer_init();
  });
}

void OutputModule::answer_init() {
  init_pending_ = false;
  deadline_.cancel();
  write_(reply::init_ok(voices_.empty() ? "avspeech: avspeechd at " + options_.server + " is not there yet"
                                        : "avspeech: speaking through avspeechd at " + options_.server));
}

void OutputModule::handle(SpeakCommand message) {
  if (state_ != State::idle) return cannot_speak("a message came while another is speaking");
  if (message.oversized)
    return cannot_speak("the message is over " + std::to_string(options_.max_message_bytes) + " bytes");
  if (message.text.empty()) return cannot_speak("the message is empty");
  if (const auto bad = utf8::first_invalid_byte(message.text))
    return cannot_speak("the message is not valid UTF-8 (byte " + std::to_string(*bad) + ")");
  message_ = std::move(message);
  began_ = stop_wanted_ = pause_wanted_ = pausing_ = false;
  utterance_ = 0;
  state_ = State::waiting;
  deadline_.expires_after(options_.answer_timeout);
  deadline_.async_wait([this](boost::system::error_code ec) {
    if (!ec && (state_ == State::waiting || state_ == State::asking))
      cannot_speak("avspeechd at " + options_.server + " did not answer in time");
  });
  if (link_.welcomed()) return send_speak();
  hurry_link();
}

void OutputModule::hurry_link() {
  // The message waits for avspeechd: no backoff of seconds between tries while it does.
  if (state_ != State::waiting || link_.welcomed()) return;
  link_.hurry();
  hurry_timer_.expires_after(kHurryEvery);
  hurry_timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) hurry_link();
  });
}

void OutputModule::send_speak() {
  v1::Request r;
  *r.mutable_speak() = settings_.speak(message_, voices_);
  state_ = State::asking;
  speak_request_ = link_.request(std::move(r));
}

void OutputModule::cannot_speak(const std::string& why) {
  log_.warn("cannot speak: " + why);
  write_(reply::kCantSpeak);
  if (state_ == State::waiting || state_ == State::asking) {
    state_ = State::idle;
    deadline_.cancel();
  }
}

void OutputModule::handle(StopCommand) {
  if (state_ == State::speaking) return request_stop();
  if (state_ == State::asking) stop_wanted_ = true;  // once avspeechd names the utterance
}

void OutputModule::handle(PauseCommand) {
  if (state_ == State::speaking || state_ == State::asking) pause_wanted_ = true;
}

void OutputModule::request_stop() {
  // speech-dispatcher's STOP means silence now for its own message: the Stop names it, so
  // what other clients of avspeechd have playing or queued goes on.
  v1::Request r;
  r.mutable_stop()->set_utterance(utterance_);
  link_.request(std::move(r));
}

void OutputModule::handle(SetCommand set) {
  bool ok = !set.malformed;
  for (const auto& [name, value] : set.parameters) {
    if (!settings_.set(name, value)) {
      log_.warn("SET " + printable(name, 64) + "=" + printable(value, 64) + ": not a value it can take");
      ok = false;
    }
  }
  write_(set.malformed ? reply::kBadSyntax : ok ? reply::kSettingsReceived : reply::kBadParameter);
}

void OutputModule::handle(AudioCommand audio) {
  // speech-dispatcher first offers to play the audio itself ("server"). avspeechd plays it,
  // on its own clock, so the offer is declined and the module's own output taken.
  for (const auto& [name, value] : audio.parameters)
    if (name == "audio_output_method" && value == "server") return write_(reply::kBadParameter);
  write_(audio.malformed ? reply::kBadSyntax : reply::kAudioInitialized);
}

void OutputModule::handle(LogLevelCommand level) {
  write_(level.malformed ? reply::kBadSyntax : reply::kLogLevelSet);
}

void OutputModule::handle(const ListVoicesCommand& list) { write_(reply::voice_list(voice_lines(voices_, list))); }

void OutputModule::handle(const DebugCommand& debug) {
  // The module logs on its standard error, which speech-dispatcher already keeps.
  write_(debug.malformed ? std::string(reply::kBadSyntax) : reply::debugging(debug.on));
}

void OutputModule::handle(QuitCommand) {
  if (state_ == State::speaking) request_stop();
  write_(reply::kQuit);
  quit_();
}

void OutputModule::handle(const UnknownCommand& unknown) {
  log_.warn("unknown command from speech-dispatcher: " + printable(unknown.line, 80));
  write_(reply::kUnknownCommand);
}

// --- avspeechd ----------------------------------------------------------------------------

void OutputModule::on_welcome(const v1::Welcome& welcome) {
  log_.info("connected to " + printable(welcome.server_name(), 80) + " at " + options_.server);
  v1::Request subscribe;  // index marks reach subscribers only
  subscribe.mutable_subscribe();
  link_.request(std::move(subscribe));
  v1::Request voices;
  voices.mutable_list_voices();
  voices_request_ = link_.request(std::move(voices));
  if (state_ == State::waiting) send_speak();
}

void OutputModule::on_refused(const v1::Error& error) {
  log_.error("avspeechd refused the module: " + printable(error.message(), 200) +
             (error.code() == v1::ERROR_UNAUTHORIZED ? " (check token or token-file)" : ""));
}

void OutputModule::on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds> retry_in) {
  log_.warn("avspeechd at " + options_.server + ": " + why +
            (retry_in ? "; retrying in " + std::to_string(retry_in->count()) + " ms" : ""));
  // What it was playing is gone with it; a message not sent yet waits for the next connection.
  if (state_ == State::asking) {
    state_ = State::waiting;
  } else if (state_ == State::speaking) {
    finish(event::kStop);
  }
}

void OutputModule::on_message(const v1::Envelope& message) {
  if (message.has_result()) {
    const v1::Result& r = message.result();
    if (r.request_id() == voices_request_) {
      voices_.assign(r.voices().voices().begin(), r.voices().voices().end());
      if (init_pending_) answer_init();
    } else if (r.request_id() == speak_request_ && state_ == State::asking && r.has_speak()) {
      state_ = State::speaking;
      utterance_ = r.speak().utterance();
      deadline_.cancel();
      write_(reply::kSpeaking);
      if (stop_wanted_) request_stop();
    }
  } else if (message.has_error()) {
    const v1::Error& e = message.error();
    if (e.request_id() == speak_request_ && state_ == State::asking) {
      cannot_speak("avspeechd: " + e.message());
    } else {
      log_.warn("avspeechd: " + printable(e.message(), 200));
    }
  } else if (message.has_utterance_event() && state_ == State::speaking &&
             message.utterance_event().utterance() == utterance_) {
    on_event(message.utterance_event());
  }
}

void OutputModule::begin_if_needed() {
  if (std::exchange(began_, true)) return;
  write_(event::kBegin);
}

void OutputModule::on_event(const v1::UtteranceEvent& e) {
  switch (e.kind()) {
    case v1::UtteranceEvent::STARTED: return begin_if_needed();
    case v1::UtteranceEvent::MARK:
      if (pausing_) return;  // past the place it pauses at: speech-dispatcher resumes from there
      begin_if_needed();
      write_(event::index_mark(e.mark()));
      if (pause_wanted_ && e.mark().starts_with(kResumableMark)) {
        pausing_ = true;
        request_stop();
      }
      return;
    case v1::UtteranceEvent::FINISHED: return finish(event::kEnd);
    case v1::UtteranceEvent::CANCELLED: return finish(pausing_ ? event::kPause : event::kStop);
    case v1::UtteranceEvent::FAILED:
      log_.warn("avspeechd could not speak the message: " + printable(e.message(), 200));
      return finish(event::kStop);
    default: return;  // words: speech-dispatcher has no use for them
  }
}

void OutputModule::finish(std::string_view event) {
  // Every END, STOP or PAUSE follows a BEGIN, even for a message stopped before its sound.
  begin_if_needed();
  write_(event);
  state_ = State::idle;
  utterance_ = 0;
}

}  // namespace avspeech::speechd
