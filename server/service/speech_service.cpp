#include "server/service/speech_service.hpp"

#include <algorithm>

#include "common/anchor_proto.hpp"
#include "common/protocol_constants.hpp"
#include "common/timeline_proto.hpp"

namespace avspeech {

namespace asio = boost::asio;

// Carries the engine thread's news to the network thread. Shared with every SinkWriter so
// it outlives the service if the engine is still finishing an utterance.
class SpeechService::EngineBridge final : public TimelineListener {
 public:
  EngineBridge(asio::io_context& io, SpeechService* service) : io_(io), service_(service) {}
  void detach() { service_ = nullptr; }  // network thread only

  void on_timeline(UtteranceId id, const TimelineChunk& chunk) override {
    post([id, chunk](SpeechService& s) { s.on_timeline(id, s.engine_.sample_rate(), chunk); });
  }
  void on_utterance_finished(UtteranceId id, const SynthesisOutcome& outcome) override {
    post([id, outcome](SpeechService& s) { s.on_synthesized(id, outcome); });
  }

 private:
  template <typename F>
  void post(F f) {
    asio::post(io_, [this, keep = shared_from_this_(), f = std::move(f)] {
      if (service_) f(*service_);
    });
  }
  std::shared_ptr<EngineBridge> shared_from_this_() { return self_.lock(); }

  asio::io_context& io_;
  SpeechService* service_;

 public:
  std::weak_ptr<EngineBridge> self_;
};

SpeechService::SpeechService(asio::io_context& io, SpeechEngine& engine, AudioSink& sink, Logger& log,
                             ServiceOptions options)
    : io_(io), engine_(engine), sink_(sink), log_(log), options_(std::move(options)),
      bridge_(std::make_shared<EngineBridge>(io, this)), timer_(io), token_guard_(options_.token_guard) {
  bridge_->self_ = bridge_;
  expression_.set_emotion(v1::EMOTION_NEUTRAL);
}

SpeechService::~SpeechService() { bridge_->detach(); }

void SpeechService::start() { poll_clock(); }

void SpeechService::stop() {
  stopped_ = true;
  timer_.cancel();
  engine_.cancel_all();
  sink_.flush();
}

void SpeechService::on_message(ClientLink& link, const v1::Envelope& message) {
  Client fresh;
  fresh.link = &link;
  auto [it, added] = clients_.try_emplace(link.link_id(), fresh);
  Client& client = it->second;
  if (client.role == v1::ROLE_UNSPECIFIED) {
    if (!message.has_hello()) {
      send_error(link, v1::ERROR_BAD_MESSAGE, "the first message must be a hello");
      link.close_after_flush();
      return;
    }
    on_hello(client, message.hello());
    return;
  }
  if (message.has_request()) {
    on_request(client, message.request());
  } else if (message.has_hello()) {
    send_error(link, v1::ERROR_BAD_MESSAGE, "hello was already received on this connection");
  } else {
    send_error(link, v1::ERROR_BAD_MESSAGE, "clients may send hello, clock_request and request messages only");
  }
}

void SpeechService::on_disconnect(ClientLink& link) {
  const auto it = clients_.find(link.link_id());
  if (it == clients_.end()) return;
  if (it->second.role != v1::ROLE_UNSPECIFIED && !it->second.holds_token) --admitted_without_token_;
  clients_.erase(it);
}

bool SpeechService::refuse_hello(Client& client, const v1::Hello& hello) {
  ClientLink& link = *client.link;
  const auto refuse = [&](v1::ErrorCode code, const std::string& why) {
    send_error(link, code, why);
    link.close_after_flush();
    return true;
  };
  if (hello.protocol_version() != protocol::kVersion)
    return refuse(v1::ERROR_VERSION_MISMATCH, "this server speaks protocol version " + std::to_string(protocol::kVersion) +
                                                  ", the client " + std::to_string(hello.protocol_version()));
  if (hello.role() != v1::ROLE_DISPLAY && hello.role() != v1::ROLE_CONTROL)
    return refuse(v1::ERROR_BAD_MESSAGE, "hello must name a role: ROLE_DISPLAY or ROLE_CONTROL");
  const bool needs_token = hello.role() == v1::ROLE_CONTROL ? options_.require_token_for_control
                                                            : options_.require_token_for_display;
  // A token that is sent is checked, also where it is not needed (a display that may watch
  // without one): it decides calibration rights, so guessing it is throttled all the same.
  if (!options_.token.empty() && !hello.token().empty()) {
    const auto now = TokenGuard::Clock::now();
    if (const auto wait = token_guard_.wait(link.address(), now); wait.count() > 0) {
      log_.peer(link.address(), LogLevel::debug, link.peer() + ": token not checked, throttled after failed attempts");
      if (needs_token)
        return refuse(v1::ERROR_UNAUTHORIZED, "too many failed token attempts from this address; try again in " +
                                                  std::to_string((wait.count() + 999) / 1000) + " s");
    } else if (tokens_equal(hello.token(), options_.token)) {
      client.holds_token = true;
      token_guard_.succeeded(link.address());
    } else {
      const auto penalty = token_guard_.failed(link.address(), now);
      log_.peer(link.address(), LogLevel::warning,
                link.peer() + ": wrong token" +
                    (penalty.count() > 0 ? "; its tokens are not checked for " + std::to_string(penalty.count()) + " ms"
                                         : ""));
      if (needs_token) return refuse(v1::ERROR_UNAUTHORIZED, "wrong access token");
    }
  }
  if (needs_token && !client.holds_token) {
    log_.peer(link.address(), LogLevel::warning, link.peer() + ": refused, no token");
    return refuse(v1::ERROR_UNAUTHORIZED, "this server needs an access token");
  }
  if (!client.holds_token && admitted_without_token_ >= options_.max_clients) {
    log_.peer(link.address(), LogLevel::warning, link.peer() + ": refused, connection limit reached");
    return refuse(v1::ERROR_TOO_MANY_CONNECTIONS,
                  "the server has " + std::to_string(admitted_without_token_) + " connections, its limit");
  }
  return false;
}

void SpeechService::on_hello(Client& client, const v1::Hello& hello) {
  ClientLink& link = *client.link;
  // Before this client counts as a display: a joiner gets each timeline whole (below), so
  // what is waiting to be published must reach the others first, not the joiner twice.
  while (!unpublished_.empty()) publish_timeline(unpublished_.begin()->first, engine_.sample_rate());
  if (refuse_hello(client, hello)) return;
  client.role = hello.role();
  client.name = hello.client_name();
  if (!client.holds_token) ++admitted_without_token_;
  link.admit();
  // Calibration clicks interrupt nobody's speech but are heard by everyone: a display may
  // ask for them only with what a control client would need.
  client.may_calibrate = client.role == v1::ROLE_CONTROL ||
                         (!hello.token().empty() && (!options_.require_token_for_control || client.holds_token));
  log_.peer(link.address(), LogLevel::info,
            link.peer() + ": " + (client.role == v1::ROLE_DISPLAY ? "display" : "control") + " \"" +
                printable(client.name, 128) + "\" connected");

  v1::Envelope welcome;
  auto* w = welcome.mutable_welcome();
  w->set_protocol_version(protocol::kVersion);
  w->set_server_name(options_.name);
  w->set_sample_rate(engine_.sample_rate());
  *w->mutable_status() = status();
  w->set_server_time_ns(to_ns(server_now()));
  link.send(welcome);
  if (client.role != v1::ROLE_DISPLAY) return;

  // A display joining mid-utterance gets everything it needs to draw the right mouth now,
  // however large: it does not count against its queue's bound.
  v1::Envelope e;
  *e.mutable_expression() = expression_;
  link.send_uncounted(e);
  for (const auto& [id, u] : utterances_) {
    v1::Envelope t;
    *t.mutable_timeline() = to_proto(u.timeline.as_chunk(), id, u.timeline.sample_rate());
    link.send_uncounted(t);
  }
  for (const auto& anchor : recent_anchors_) {
    v1::Envelope a;
    *a.mutable_anchor() = anchor;
    link.send_uncounted(a);
  }
}

void SpeechService::on_request(Client& client, const v1::Request& request) {
  ClientLink& link = *client.link;
  const auto done = [&] {
    v1::Result r;
    r.mutable_done();
    r.set_request_id(request.id());
    send_result(link, std::move(r));
  };
  const bool controls = request.has_speak() || request.has_stop() || request.has_pause() || request.has_resume() ||
                        request.has_set_expression();
  if (controls && client.role != v1::ROLE_CONTROL) {
    send_error(link, v1::ERROR_UNAUTHORIZED, "displays may only ask for status, voices and events", request.id());
    return;
  }
  if (request.has_calibrate() && !client.may_calibrate) {
    send_error(link, v1::ERROR_UNAUTHORIZED, "a display needs the control token to ask for calibration clicks",
               request.id());
    return;
  }
  switch (request.action_case()) {
    case v1::Request::kSpeak: speak(client, request); break;
    case v1::Request::kCalibrate: calibrate(client, request); break;
    case v1::Request::kStop:
      stop_all();
      done();
      break;
    case v1::Request::kPause:
      sink_.set_paused(true);
      done();
      break;
    case v1::Request::kResume:
      sink_.set_paused(false);
      done();
      break;
    case v1::Request::kSetExpression: {
      const auto& x = request.set_expression();
      if (!v1::Emotion_IsValid(x.emotion()) || x.intensity_percent() > 100) {
        send_error(link, v1::ERROR_INVALID_ARGUMENT, "expression needs a known emotion and an intensity of 0..100",
                   request.id());
        return;
      }
      expression_ = x;
      expression_.set_server_time_ns(to_ns(server_now()));
      v1::Envelope e;
      *e.mutable_expression() = expression_;
      broadcast_to_displays(e);
      done();
      break;
    }
    case v1::Request::kListVoices: {
      v1::Result r;
      r.set_request_id(request.id());
      for (const VoiceInfo& v : engine_.voices()) {
        auto* out = r.mutable_voices()->add_voices();
        out->set_name(v.name);
        out->set_identifier(v.identifier);
        for (const auto& l : v.languages) out->add_languages(l);
        out->set_gender(std::string(gender_name(v.gender)));
      }
      send_result(link, std::move(r));
      break;
    }
    case v1::Request::kGetStatus: {
      v1::Result r;
      r.set_request_id(request.id());
      *r.mutable_status() = status();
      send_result(link, std::move(r));
      break;
    }
    case v1::Request::kSubscribe:
      client.subscribed = true;
      client.word_events = request.subscribe().words();
      done();
      break;
    case v1::Request::ACTION_NOT_SET:
      send_error(link, v1::ERROR_BAD_MESSAGE, "request has no action", request.id());
      break;
  }
}

void SpeechService::speak(Client& client, const v1::Request& request) {
  ClientLink& link = *client.link;
  const v1::Speak& s = request.speak();
  if (s.text().size() > options_.max_text_bytes) {
    send_error(link, v1::ERROR_INVALID_ARGUMENT,
               "text is " + std::to_string(s.text().size()) + " bytes; the limit is " +
                   std::to_string(options_.max_text_bytes),
               request.id());
    return;
  }
  SpeechRequest r;
  r.text = s.text();
  r.ssml = s.ssml();
  r.voice = s.voice().empty() ? options_.default_voice : s.voice();
  if (s.has_rate()) r.rate_wpm = s.rate();
  if (s.has_pitch()) r.pitch = s.pitch();
  if (s.has_volume()) r.volume = s.volume();
  std::optional<ServerTime> start_dac;
  if (s.has_start_at_server_ns() && !scheduled_start(link, request, s.start_at_server_ns(), start_dac)) return;
  auto consumer = std::make_shared<SinkWriter>(sink_, bridge_, start_dac);
  if (auto accepted = enqueue(client, request, s.interrupt(), std::move(r), std::move(consumer))) {
    v1::Result result;
    result.set_request_id(request.id());
    *result.mutable_speak() = *accepted;
    send_result(link, std::move(result));
  }
}

void SpeechService::calibrate(Client& client, const v1::Request& request) {
  ClientLink& link = *client.link;
  const v1::Calibrate& c = request.calibrate();
  std::shared_ptr<ClickTrack> track;
  try {
    track = std::make_shared<ClickTrack>(options_.calibration, c.clicks(), std::chrono::milliseconds(c.interval_ms()),
                                         engine_.sample_rate());
  } catch (const std::invalid_argument& e) {
    send_error(link, v1::ERROR_INVALID_ARGUMENT, e.what(), request.id());
    return;
  }
  std::optional<ServerTime> start_dac;
  if (c.has_start_at_server_ns() && !scheduled_start(link, request, c.start_at_server_ns(), start_dac)) return;
  auto consumer = std::make_shared<SinkWriter>(sink_, bridge_, start_dac);
  if (auto accepted = enqueue(client, request, c.interrupt(), std::move(track), std::move(consumer))) {
    log_.info(link.peer() + ": calibration clicks queued as utterance " + std::to_string(accepted->utterance()));
    v1::Result result;
    result.set_request_id(request.id());
    *result.mutable_calibrate() = *accepted;
    send_result(link, std::move(result));
  }
}

bool SpeechService::scheduled_start(ClientLink& link, const v1::Request& request, std::int64_t heard_at_ns,
                                    std::optional<ServerTime>& start_dac) {
  const ServerTime heard_at = from_ns(heard_at_ns);
  const ServerTime now = server_now();
  if (heard_at <= now || heard_at - now > protocol::kMaxScheduleAhead) {
    send_error(link, v1::ERROR_INVALID_ARGUMENT,
               heard_at <= now ? "the start time has passed (" + std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(now - heard_at).count()) +
                                     " ms ago)"
                               : "the start time is more than an hour ahead",
               request.id());
    return false;
  }
  // The sink schedules by DAC time; what is heard comes the extra output latency later.
  start_dac = heard_at - sink_.clock().extra_output_latency();
  return true;
}

std::optional<v1::SpeakAccepted> SpeechService::enqueue(Client& client, const v1::Request& request, bool interrupt,
                                                        EngineWork work, std::shared_ptr<UtteranceConsumer> consumer) {
  ClientLink& link = *client.link;
  const std::size_t live = live_utterances();
  if (!interrupt && live >= options_.max_queued_utterances) {
    send_error(link, v1::ERROR_QUEUE_FULL,
               "the speech queue holds " + std::to_string(live) + " utterances, its limit", request.id());
    return std::nullopt;
  }
  UtteranceId id = 0;
  try {
    auto* speech = std::get_if<SpeechRequest>(&work);
    if (speech) engine_.check(*speech);  // a refused interrupting request must not have stopped anything
    if (interrupt) stop_all();
    id = speech ? engine_.enqueue(std::move(*speech), std::move(consumer))
                : engine_.enqueue_generated(std::get<std::shared_ptr<UtteranceSource>>(std::move(work)),
                                            std::move(consumer));
  } catch (const std::invalid_argument& e) {
    send_error(link, v1::ERROR_INVALID_ARGUMENT, e.what(), request.id());
    return std::nullopt;
  } catch (const std::exception& e) {
    send_error(link, v1::ERROR_SHUTTING_DOWN, e.what(), request.id());
    return std::nullopt;
  }
  const auto position = static_cast<std::uint32_t>(live_utterances());
  utterances_.emplace(id, Utterance{id, request.id(), link.link_id(), UtteranceTimeline(id, engine_.sample_rate())});
  v1::SpeakAccepted accepted;
  accepted.set_utterance(id);
  accepted.set_queue_position(position);
  return accepted;
}

std::size_t SpeechService::live_utterances() const {
  return static_cast<std::size_t>(std::count_if(utterances_.begin(), utterances_.end(),
                                                [](const auto& u) { return !u.second.ended && !u.second.cancelled; }));
}

void SpeechService::stop_all() {
  engine_.cancel_all();
  sink_.flush();
  sink_.set_paused(false);
  // From now on none of them is playing or queued, though the clock reports the stop only
  // once the flush reaches the device.
  for (auto& [id, u] : utterances_) u.cancelled = true;
  // Utterances fully synthesized but not yet heard are dropped by the flush without an
  // anchor: end them here. Those still synthesizing end when the engine reports them.
  std::vector<UtteranceId> dropped;
  for (const auto& [id, u] : utterances_)
    if (u.synthesized && !u.started && !u.ended) dropped.push_back(id);
  for (const UtteranceId id : dropped) end_utterance(id, v1::UtteranceEvent::CANCELLED, server_now());
}

void SpeechService::on_timeline(UtteranceId id, int sample_rate, const TimelineChunk& chunk) {
  auto it = utterances_.find(id);
  if (it == utterances_.end()) return;
  try {
    it->second.timeline.append(chunk);
  } catch (const std::exception& e) {
    log_.error("utterance " + std::to_string(id) + ": " + e.what());
    return;
  }
  // Chunks that arrive while one waits to go out travel with it: a burst of synthesis
  // reaches each display as one message, so a fan-out to many displays costs one encoding
  // and one send per display for the burst, not one per chunk.
  if (auto waiting = unpublished_.find(id); waiting != unpublished_.end()) return extend(waiting->second, chunk);
  unpublished_.emplace(id, chunk);
  asio::post(io_, [this, id, sample_rate] { publish_timeline(id, sample_rate); });
}

void SpeechService::publish_timeline(UtteranceId id, int sample_rate) {
  auto waiting = unpublished_.find(id);
  if (waiting == unpublished_.end()) return;
  v1::Envelope m;
  *m.mutable_timeline() = to_proto(waiting->second, id, sample_rate);
  unpublished_.erase(waiting);
  broadcast_to_displays(m);
}

void SpeechService::on_synthesized(UtteranceId id, const SynthesisOutcome& outcome) {
  auto it = utterances_.find(id);
  if (it == utterances_.end()) return;
  Utterance& u = it->second;
  u.synthesized = true;
  for (const auto& p : outcome.unmapped) log_.warn("phoneme \"" + p + "\" has no viseme mapping");
  using End = SynthesisOutcome::End;
  if (outcome.end == End::failed) {
    end_utterance(id, v1::UtteranceEvent::FAILED, server_now(), outcome.error);
  } else if (!u.started && (outcome.end == End::cancelled || outcome.samples == 0)) {
    // Nothing of it will be heard: there will be no anchor to end it.
    end_utterance(id, outcome.end == End::cancelled ? v1::UtteranceEvent::CANCELLED : v1::UtteranceEvent::FINISHED,
                  server_now());
  }
}

void SpeechService::poll_clock() {
  if (stopped_) return;
  for (const AudioAnchor& a : sink_.clock().poll()) on_anchor(a);
  report_words(server_now());
  timer_.expires_after(options_.clock_poll);
  timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) poll_clock();
  });
}

void SpeechService::on_anchor(const AudioAnchor& a) {
  last_anchor_ = a;
  v1::Envelope m;
  *m.mutable_anchor() = to_proto(a);
  recent_anchors_.push_back(m.anchor());
  if (recent_anchors_.size() > protocol::kAnchorsForJoiners) recent_anchors_.pop_front();
  broadcast_to_displays(m);

  auto it = utterances_.find(a.utterance);
  if (it == utterances_.end()) return;
  Utterance& u = it->second;
  using Reason = AudioAnchor::Reason;
  if (a.reason == Reason::started && !u.started) {
    u.started = true;
    v1::UtteranceEvent e;
    e.set_kind(v1::UtteranceEvent::STARTED);
    send_event_at(a.server_time, u, e);
  } else if (a.reason == Reason::ended) {
    end_utterance(a.utterance, v1::UtteranceEvent::FINISHED, a.server_time);
  } else if (a.reason == Reason::stopped) {
    end_utterance(a.utterance, v1::UtteranceEvent::CANCELLED, a.server_time);
  }
}

void SpeechService::report_words(ServerTime now) {
  const AudioClock::Reading reading = sink_.clock().at(now);
  auto it = utterances_.find(reading.utterance);
  if (it == utterances_.end()) return;
  Utterance& u = it->second;
  const auto report = [&](v1::UtteranceEvent::Kind kind, const std::string& name, SampleIndex position) {
    v1::UtteranceEvent e;
    e.set_kind(kind);
    (kind == v1::UtteranceEvent::WORD ? e.mutable_word() : e.mutable_mark())->assign(name);
    e.set_position(position);
    e.set_server_time_ns(to_ns(now));
    send_event(u, e, kind == v1::UtteranceEvent::WORD ? EventAudience::word_subscribers : EventAudience::subscribers);
  };
  const auto heard = [&](SampleIndex position) { return static_cast<double>(position) <= reading.position; };
  const auto& words = u.timeline.words();
  for (; u.next_word < words.size() && heard(words[u.next_word].start); ++u.next_word)
    report(v1::UtteranceEvent::WORD, words[u.next_word].text, words[u.next_word].start);
  const auto& marks = u.timeline.marks();
  for (; u.next_mark < marks.size() && heard(marks[u.next_mark].position); ++u.next_mark)
    report(v1::UtteranceEvent::MARK, marks[u.next_mark].name, marks[u.next_mark].position);
}

void SpeechService::end_utterance(UtteranceId id, v1::UtteranceEvent::Kind kind, ServerTime at,
                                  const std::string& message) {
  auto it = utterances_.find(id);
  if (it == utterances_.end() || it->second.ended) return;
  v1::UtteranceEvent e;
  e.set_kind(kind);
  e.set_message(message);
  send_event_at(at, it->second, e);
  // Displays keep their own copy of the timeline; the server forgets it once it is over:
  // not before `at`, so that a display joining in the output latency before the end still
  // gets the timeline of what it is about to hear.
  if (at <= server_now()) {
    utterances_.erase(it);
    return;
  }
  it->second.ended = true;
  auto timer = std::make_shared<asio::steady_timer>(io_, at);
  timer->async_wait([this, timer, id](boost::system::error_code ec) {
    if (!ec) utterances_.erase(id);
  });
}

void SpeechService::send_error(ClientLink& link, v1::ErrorCode code, const std::string& message,
                               std::uint64_t request_id) {
  v1::Envelope e;
  e.mutable_error()->set_code(code);
  e.mutable_error()->set_message(message);
  e.mutable_error()->set_request_id(request_id);
  link.send(e);
}

void SpeechService::send_result(ClientLink& link, v1::Result result) {
  v1::Envelope e;
  *e.mutable_result() = std::move(result);
  link.send(e);
}

void SpeechService::send_event_at(ServerTime at, const Utterance& u, v1::UtteranceEvent event) {
  event.set_server_time_ns(to_ns(at));
  if (at <= server_now()) {
    send_event(u, std::move(event), EventAudience::owner_and_subscribers);
    return;
  }
  // The utterance may be forgotten by then: keep what send_event needs.
  auto timer = std::make_shared<asio::steady_timer>(io_, at);
  Utterance who{u.id, u.request_id, u.owner, UtteranceTimeline(u.id, 1)};
  timer->async_wait([this, timer, who = std::move(who), event = std::move(event)](boost::system::error_code ec) {
    if (!ec && !stopped_) send_event(who, event, EventAudience::owner_and_subscribers);
  });
}

void SpeechService::send_event(const Utterance& u, v1::UtteranceEvent event, EventAudience audience) {
  event.set_utterance(u.id);
  event.set_request_id(u.request_id);
  v1::Envelope e;
  *e.mutable_utterance_event() = std::move(event);
  // Safe while sending: a send never drops a client from clients_ before it returns (ClientLink).
  for (auto& [id, client] : clients_) {
    const bool wants = audience == EventAudience::word_subscribers ? client.word_events
                       : audience == EventAudience::subscribers    ? client.subscribed
                                                                    : (client.subscribed || id == u.owner);
    if (wants && client.role == v1::ROLE_CONTROL) client.link->send(e);
  }
}

void SpeechService::broadcast_to_displays(const v1::Envelope& message) {
  const EncodedMessage encoded(message);
  for (auto& [id, client] : clients_)
    if (client.role == v1::ROLE_DISPLAY) client.link->send(encoded);
}

v1::Status SpeechService::status() const {
  v1::Status s;
  const AudioClock::Reading reading = sink_.clock().at(server_now());
  // A stopped utterance still at the DAC for the last few milliseconds is over for clients.
  const auto current = utterances_.find(reading.utterance);
  const bool cancelled = current != utterances_.end() && current->second.cancelled;
  const PlaybackState state = cancelled ? PlaybackState::stopped : reading.state;
  s.set_state(to_proto(sink_.paused() ? PlaybackState::paused : state));
  s.set_current_utterance(state == PlaybackState::stopped ? 0 : reading.utterance);
  std::uint32_t queued = 0;
  for (const auto& [id, u] : utterances_)
    if (!u.started && !u.ended && !u.cancelled && id != reading.utterance) ++queued;
  s.set_queued_utterances(queued);
  *s.mutable_expression() = expression_;
  s.set_connections(static_cast<std::uint32_t>(clients_.size()));
  s.set_audio_output(sink_.description());
  return s;
}

}  // namespace avspeech
