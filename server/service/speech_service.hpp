#pragma once
// The speech server's logic, on the network thread: handshakes and roles, the speech queue,
// control requests, and publishing each utterance's timeline, the audio clock's anchors
// and expression changes to every display. It never waits on the engine or the audio
// callback: the engine's news arrives by asio::post, the clock is polled on a timer.
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/log.hpp"
#include "server/audio/audio_sink.hpp"
#include "server/net/client_link.hpp"
#include "server/playback/click_track.hpp"
#include "server/playback/sink_writer.hpp"
#include "server/service/token_guard.hpp"
#include "server/speech/speech_engine.hpp"

namespace avspeech {

struct ServiceOptions {
  std::string name = "avspeechd";
  std::string token;                   // empty = none
  bool require_token_for_control = false;
  bool require_token_for_display = false;
  std::string default_voice;            // empty = eSpeak NG's default
  std::size_t max_text_bytes = 1 << 20;
  std::size_t max_queued_utterances = 64;
  // Clients at once that do not hold the token; those that do always get in (the server's
  // socket limit bounds them).
  std::size_t max_clients = 4096;
  TokenGuard::Options token_guard;
  std::chrono::milliseconds clock_poll{5};
  ClickTrackOptions calibration;  // the Calibrate request's clicks
};

class SpeechService final : public ClientHandler {
 public:
  SpeechService(boost::asio::io_context& io, SpeechEngine& engine, AudioSink& sink, Logger& log,
                ServiceOptions options);
  ~SpeechService() override;

  void start();
  void stop();  // cancels speech, stops the timer

  void on_message(ClientLink& link, const v1::Envelope& message) override;
  void on_disconnect(ClientLink& link) override;

  std::size_t clients() const { return clients_.size(); }

 private:
  struct Client {
    ClientLink* link = nullptr;
    v1::Role role = v1::ROLE_UNSPECIFIED;
    std::string name;
    bool subscribed = false;
    bool word_events = false;
    bool may_calibrate = false;  // control clients, and displays that presented the control token
    bool holds_token = false;
  };
  struct Utterance {
    UtteranceId id;
    std::uint64_t request_id = 0;
    std::uint64_t owner = 0;  // link id of the client that asked
    UtteranceTimeline timeline;
    bool synthesized = false;
    bool started = false;
    bool ended = false;  // its end event is out; kept until its last sample is heard
    bool cancelled = false;  // by stop or interrupt: no longer playing or queued, whatever the clock says yet
    std::size_t next_word = 0;
    std::size_t next_mark = 0;
  };
  class EngineBridge;

  void on_hello(Client& client, const v1::Hello& hello);
  void on_request(Client& client, const v1::Request& request);
  void speak(Client& client, const v1::Request& request);
  void calibrate(Client& client, const v1::Request& request);
  // What the engine is asked to play: speech, or a ready-made utterance (calibration clicks).
  using EngineWork = std::variant<SpeechRequest, std::shared_ptr<UtteranceSource>>;
  // What Speak and Calibrate share: the queue limit, the engine's check, interrupt and
  // queueing. Sends the Error itself; returns what the Result should say.
  std::optional<v1::SpeakAccepted> enqueue(Client& client, const v1::Request& request, bool interrupt,
                                           EngineWork work, std::shared_ptr<UtteranceConsumer> consumer);
  void stop_all();
  std::size_t live_utterances() const;  // synthesizing, queued or playing, and not cancelled
  // Checks a start_at_server_ns and turns it into the sink's DAC time; sends the Error and
  // returns false when it is past or too far ahead.
  bool scheduled_start(ClientLink& link, const v1::Request& request, std::int64_t heard_at_ns,
                       std::optional<ServerTime>& start_dac);

  // From the engine thread, via post.
  void on_timeline(UtteranceId id, int sample_rate, const TimelineChunk& chunk);
  void publish_timeline(UtteranceId id, int sample_rate);
  void on_synthesized(UtteranceId id, const SynthesisOutcome& outcome);

  void poll_clock();
  void on_anchor(const AudioAnchor& anchor);
  void report_words(ServerTime now);  // and marks
  // Sends the event when the anchor's DAC time comes, not when the anchor is issued
  // (anchors run ahead by the output latency); `at` = now for events with no anchor.
  void end_utterance(UtteranceId id, v1::UtteranceEvent::Kind kind, ServerTime at, const std::string& message = {});
  void send_event_at(ServerTime at, const Utterance& u, v1::UtteranceEvent event);

  void send_error(ClientLink& link, v1::ErrorCode code, const std::string& message, std::uint64_t request_id = 0);
  void send_result(ClientLink& link, v1::Result result);
  enum class EventAudience { owner_and_subscribers, subscribers, word_subscribers };
  void send_event(const Utterance& u, v1::UtteranceEvent event, EventAudience audience);
  bool refuse_hello(Client& client, const v1::Hello& hello);  // sends the Error and closes; true if refused
  void broadcast_to_displays(const v1::Envelope& message);
  v1::Status status() const;

  boost::asio::io_context& io_;
  SpeechEngine& engine_;
  AudioSink& sink_;
  Logger& log_;
  ServiceOptions options_;
  std::shared_ptr<EngineBridge> bridge_;
  boost::asio::steady_timer timer_;
  bool stopped_ = false;

  std::map<std::uint64_t, Client> clients_;
  std::size_t admitted_without_token_ = 0;  // clients whose hello was accepted, without the token
  TokenGuard token_guard_;
  std::map<UtteranceId, Utterance> utterances_;  // synthesizing, queued or playing
  // Timeline chunks received from the engine and not yet broadcast: a burst goes out as one.
  std::map<UtteranceId, TimelineChunk> unpublished_;
  std::deque<v1::AudioAnchor> recent_anchors_;   // the newest few, for late joiners
  std::optional<AudioAnchor> last_anchor_;
  v1::Expression expression_;
};


}  // namespace avspeech
