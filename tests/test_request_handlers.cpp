// The speech service's request handlers, each alone behind fake ClientLinks, and the
// dispatcher that picks them: one answer per request, naming its id; a client's role decides
// what it may ask; what a handler changes reaches the clients it should. The engine (real
// eSpeak NG) and a virtual sink are real; there are no sockets.
// ctest-labels: server;unit
// ctest-link: avspeech_server
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/protocol_constants.hpp"
#include "common/speech_engine/audio/virtual_sink.hpp"
#include "server/service/handlers/calibrate_handler.hpp"
#include "server/service/handlers/get_status_handler.hpp"
#include "server/service/handlers/list_voices_handler.hpp"
#include "server/service/handlers/pause_resume_handler.hpp"
#include "server/service/handlers/set_expression_handler.hpp"
#include "server/service/handlers/speak_handler.hpp"
#include "server/service/handlers/stop_handler.hpp"
#include "server/service/handlers/subscribe_handler.hpp"
#include "server/service/speech_service.hpp"
#include "server/service/utterances.hpp"
#include "tests/support/fake_client_link.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using test::FakeClientLink;

namespace {

VirtualSink::Options quick_sink() {
  VirtualSink::Options o;
  o.sample_rate = test::shared_engine().sample_rate();
  o.latency = std::chrono::milliseconds(20);
  return o;
}

// A client of `clients` as the service records it after an accepted hello.
ServiceClient& admitted(Clients& clients, FakeClientLink& link, v1::Role role) {
  ServiceClient& c = clients.of(link);
  clients.admit(c, role, "test");
  return c;
}

v1::Request request(std::uint64_t id) {
  v1::Request r;
  r.set_id(id);
  return r;
}

// The one answer to request `id` on `link` (fails the test unless there is exactly one).
v1::Envelope only_answer(const FakeClientLink& link, std::uint64_t id) {
  const auto answers = link.answers_to(id);
  REQUIRE(answers.size() == 1);
  return answers.front();
}

v1::ErrorCode error_of(const FakeClientLink& link, std::uint64_t id) {
  const v1::Envelope a = only_answer(link, id);
  REQUIRE(a.has_error());
  return a.error().code();
}

bool has_event(const FakeClientLink& link, std::uint64_t utterance, v1::UtteranceEvent::Kind kind) {
  for (const auto& e : link.events_of(utterance))
    if (e.kind() == kind) return true;
  return false;
}

// Runs the network thread's work until `condition` holds or `limit` passes.
bool run_until(boost::asio::io_context& io, const std::function<bool()>& condition,
               std::chrono::milliseconds limit = std::chrono::seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!condition() && std::chrono::steady_clock::now() < deadline) {
    io.restart();
    io.run_for(std::chrono::milliseconds(10));
  }
  return condition();
}

// The parts SpeakHandler, CalibrateHandler and StopHandler act on. (The anchor feed's callback
// reaches `queue`, declared after it, only once io runs, after construction.)
struct QueueWorld {
  explicit QueueWorld(std::size_t max_queued = 64)
      : sink(quick_sink()),
        utterances(io, clients),
        anchors(io, sink.clock(), utterances, clients, std::chrono::milliseconds(5), [this] { queue.publish_pending(); }),
        queue(io, test::shared_engine(), sink, utterances, clients, log, max_queued) {
    anchors.start();
  }
  ~QueueWorld() {
    anchors.stop();
    utterances.stop();
    queue.shut_down();
    // The engine (shared by the tests) posts its last news into `io`: let it finish first.
    test::wait_until([] { return test::shared_engine().pending() == 0; }, std::chrono::seconds(10));
    run_for(std::chrono::milliseconds(50));
  }
  void run_for(std::chrono::milliseconds time) {
    io.restart();
    io.run_for(time);
  }
  boost::asio::io_context io;
  Logger log{"test", LogLevel::off};
  VirtualSink sink;
  Clients clients;
  Utterances utterances;
  AnchorFeed anchors;
  SpeechQueue queue;
};

v1::Request speak(std::uint64_t id, const std::string& text) {
  v1::Request r = request(id);
  r.mutable_speak()->set_text(text);
  return r;
}

}  // namespace

TEST_CASE("Subscribe: the client gets events from now on, words when it asks") {
  Clients clients;
  FakeClientLink link(1);
  ServiceClient& client = admitted(clients, link, v1::ROLE_CONTROL);
  SubscribeHandler handler;
  v1::Request r = request(7);
  r.mutable_subscribe()->set_words(true);
  Reply reply(link, r.id());
  handler.handle(client, r, reply);
  CHECK(client.subscribed);
  CHECK(client.word_events);
  CHECK(only_answer(link, 7).result().has_done());
  CHECK(reply.answers() == 1);
}

TEST_CASE("Pause and Resume: one handler, the sink holds and plays on") {
  VirtualSink sink(quick_sink());
  Clients clients;
  FakeClientLink link(1);
  ServiceClient& client = admitted(clients, link, v1::ROLE_CONTROL);
  PauseResumeHandler handler(sink);
  CHECK(handler.actions() == std::vector{v1::Request::kPause, v1::Request::kResume});
  v1::Request pause = request(1);
  pause.mutable_pause();
  Reply first(link, 1);
  handler.handle(client, pause, first);
  CHECK(sink.paused());
  v1::Request resume = request(2);
  resume.mutable_resume();
  Reply second(link, 2);
  handler.handle(client, resume, second);
  CHECK_FALSE(sink.paused());
  CHECK(only_answer(link, 1).result().has_done());
  CHECK(only_answer(link, 2).result().has_done());
}

TEST_CASE("SetExpression: a known emotion reaches every display, stamped; a bad one changes nothing") {
  Clients clients;
  FakeClientLink control_link(1), display_link(2);
  ServiceClient& control = admitted(clients, control_link, v1::ROLE_CONTROL);
  admitted(clients, display_link, v1::ROLE_DISPLAY);
  FaceExpression expression(clients);
  SetExpressionHandler handler(expression);

  v1::Request unknown = request(1);
  unknown.mutable_set_expression()->set_emotion(static_cast<v1::Emotion>(99));
  Reply r1(control_link, 1);
  handler.handle(control, unknown, r1);
  CHECK(error_of(control_link, 1) == v1::ERROR_INVALID_ARGUMENT);

  v1::Request too_strong = request(2);
  too_strong.mutable_set_expression()->set_emotion(v1::EMOTION_HAPPY);
  too_strong.mutable_set_expression()->set_intensity_percent(101);
  Reply r2(control_link, 2);
  handler.handle(control, too_strong, r2);
  CHECK(error_of(control_link, 2) == v1::ERROR_INVALID_ARGUMENT);
  CHECK(display_link.received.empty());
  CHECK(expression.current().emotion() == v1::EMOTION_NEUTRAL);

  v1::Request happy = request(3);
  happy.mutable_set_expression()->set_emotion(v1::EMOTION_HAPPY);
  happy.mutable_set_expression()->set_intensity_percent(60);
  const auto before = to_ns(server_now());
  Reply r3(control_link, 3);
  handler.handle(control, happy, r3);
  CHECK(only_answer(control_link, 3).result().has_done());
  REQUIRE(display_link.received.size() == 1);
  const v1::Expression& sent = display_link.received[0].expression();
  CHECK(sent.emotion() == v1::EMOTION_HAPPY);
  CHECK(sent.intensity_percent() == 60);
  CHECK(sent.server_time_ns() >= before);
  CHECK(display_link.broadcasts == 1);
  // The control client gets its Done, not the expression.
  CHECK(control_link.received.size() == 3);
}

TEST_CASE("Look: a direction within range reaches every display, stamped; out of range or NaN changes nothing") {
  Clients clients;
  FakeClientLink control_link(1), display_link(2);
  ServiceClient& control = admitted(clients, control_link, v1::ROLE_CONTROL);
  admitted(clients, display_link, v1::ROLE_DISPLAY);
  FaceLookDirection look(clients, v1::Look{});
  LookHandler handler(look);
  std::uint64_t id = 0;
  const std::vector<std::pair<double, double>> refused = {{61, 0}, {0, -41}, {std::nan(""), 0}, {0, HUGE_VAL}};
  for (const auto& [yaw, pitch] : refused) {
    v1::Request bad = request(++id);
    bad.mutable_look()->set_yaw_deg(yaw);
    bad.mutable_look()->set_pitch_deg(pitch);
    Reply r(control_link, id);
    handler.handle(control, bad, r);
    CHECK(error_of(control_link, id) == v1::ERROR_INVALID_ARGUMENT);
  }
  CHECK(display_link.received.empty());
  v1::Request left = request(++id);
  left.mutable_look()->set_yaw_deg(30);
  left.mutable_look()->set_pitch_deg(-5);
  Reply r(control_link, id);
  handler.handle(control, left, r);
  CHECK(only_answer(control_link, id).result().has_done());
  REQUIRE(display_link.received.size() == 1);
  CHECK(display_link.received[0].look().yaw_deg() == 30);
  CHECK(display_link.received[0].look().pitch_deg() == -5);
  CHECK(display_link.received[0].look().server_time_ns() > 0);
  CHECK(look.current().yaw_deg() == 30);
}

TEST_CASE("ListVoices: each voice with its languages and gender by name") {
  const std::vector<VoiceInfo> voices = {{"A", "x/a", {"en-us", "en"}, VoiceGender::male, 0},
                                         {"B", "x/b", {"de"}, VoiceGender::female, 0},
                                         {"C", "x/c", {}, VoiceGender::unknown, 0}};
  Clients clients;
  FakeClientLink link(1);
  ServiceClient& client = admitted(clients, link, v1::ROLE_DISPLAY);
  ListVoicesHandler handler(voices);
  CHECK(handler.permission() == RequestHandler::Permission::anyone);
  v1::Request r = request(4);
  r.mutable_list_voices();
  Reply reply(link, 4);
  handler.handle(client, r, reply);
  const v1::Envelope answer = only_answer(link, 4);
  const auto& listed = answer.result().voices().voices();
  REQUIRE(listed.size() == 3);
  CHECK(listed[0].identifier() == "x/a");
  CHECK(listed[0].languages(1) == "en");
  CHECK(listed[0].gender() == "male");
  CHECK(listed[1].gender() == "female");
  CHECK(listed[2].gender() == "unknown");
}

TEST_CASE("GetStatus: what plays, the connections and the audio output") {
  boost::asio::io_context io;
  VirtualSink sink(quick_sink());
  Clients clients;
  FakeClientLink a(1), b(2);
  ServiceClient& client = admitted(clients, a, v1::ROLE_DISPLAY);
  admitted(clients, b, v1::ROLE_CONTROL);
  Utterances utterances(io, clients);
  FaceExpression expression(clients);
  FaceLookDirection look(clients, v1::Look{});
  StatusReport status(sink, utterances, expression, look, clients);
  GetStatusHandler handler(status);
  v1::Request r = request(5);
  r.mutable_get_status();
  Reply reply(a, 5);
  handler.handle(client, r, reply);
  const v1::Envelope answer = only_answer(a, 5);
  const v1::Status& s = answer.result().status();
  CHECK(s.state() == v1::PLAYBACK_STOPPED);
  CHECK(s.current_utterance() == 0);
  CHECK(s.queued_utterances() == 0);
  CHECK(s.connections() == 2);
  CHECK(s.audio_output() == sink.description());
  CHECK(s.expression().emotion() == v1::EMOTION_NEUTRAL);
}

TEST_CASE("Speak: refused before anything is queued when the text, the start time or the voice is wrong") {
  QueueWorld w;
  FakeClientLink link(1);
  ServiceClient& client = admitted(w.clients, link, v1::ROLE_CONTROL);
  SpeakHandler handler(w.queue, "", 16);
  const auto ask = [&](const v1::Request& r) {
    Reply reply(link, r.id());
    handler.handle(client, r, reply);
    CHECK(reply.answers() == 1);
  };
  ask(speak(1, "seventeen bytes!!"));
  CHECK(only_answer(link, 1).error().message() == "text is 17 bytes; the limit is 16");
  v1::Request past = speak(2, "late");
  past.mutable_speak()->set_start_at_server_ns(to_ns(server_now()) - 1'000'000'000);
  ask(past);
  CHECK(error_of(link, 2) == v1::ERROR_INVALID_ARGUMENT);
  CHECK(only_answer(link, 2).error().message().rfind("the start time has passed", 0) == 0);
  v1::Request far = speak(3, "far");
  far.mutable_speak()->set_start_at_server_ns(to_ns(server_now() + protocol::kMaxScheduleAhead) + 1'000'000'000);
  ask(far);
  CHECK(only_answer(link, 3).error().message() == "the start time is more than an hour ahead");
  v1::Request voice = speak(4, "who");
  voice.mutable_speak()->set_voice("no-such-voice");
  ask(voice);
  CHECK(error_of(link, 4) == v1::ERROR_INVALID_ARGUMENT);
  CHECK(w.utterances.all().empty());
}

TEST_CASE("Speak: accepted, its timeline to the displays, its events to the asker when heard") {
  QueueWorld w;
  FakeClientLink control_link(1), display_link(2), other_link(3);
  ServiceClient& control = admitted(w.clients, control_link, v1::ROLE_CONTROL);
  admitted(w.clients, display_link, v1::ROLE_DISPLAY);
  admitted(w.clients, other_link, v1::ROLE_CONTROL);  // not subscribed, did not ask: hears nothing
  SpeakHandler handler(w.queue, "", 1 << 20);
  Reply reply(control_link, 9);
  handler.handle(control, speak(9, "Hi."), reply);
  const v1::Envelope accepted = only_answer(control_link, 9);
  REQUIRE(accepted.result().has_speak());
  const std::uint64_t id = accepted.result().speak().utterance();
  CHECK(id != 0);
  CHECK(accepted.result().speak().queue_position() == 0);  // speaking next
  REQUIRE(run_until(w.io, [&] { return has_event(control_link, id, v1::UtteranceEvent::FINISHED); }));
  const auto events = control_link.events_of(id);
  REQUIRE(events.size() == 2);
  CHECK(events[0].kind() == v1::UtteranceEvent::STARTED);
  CHECK(events[1].kind() == v1::UtteranceEvent::FINISHED);
  for (const auto& e : events) CHECK(e.request_id() == 9);
  // Sent when the sound is heard: STARTED's time is its first sample's, before the end's.
  CHECK(events[0].server_time_ns() < events[1].server_time_ns());
  CHECK(other_link.events_of(id).empty());
  bool timeline = false, final_chunk = false;
  for (const auto& m : display_link.received)
    if (m.has_timeline() && m.timeline().utterance() == id) timeline = true, final_chunk |= m.timeline().final();
  CHECK(timeline);
  CHECK(final_chunk);
  // Forgotten once over: a later joiner gets no timeline of it.
  CHECK(run_until(w.io, [&] { return w.utterances.find(id) == nullptr; }, std::chrono::seconds(2)));
}

TEST_CASE("Speak: no anchor reaches a display before the timeline of the sound it tells of") {
  // The network thread is held up while the sound already plays, as on a busy machine: the
  // engine's chunks and the clock's first anchors then wait for it together, and the
  // anchors must still go out after the chunks they follow.
  QueueWorld w;
  FakeClientLink control_link(1), display_link(2);
  ServiceClient& control = admitted(w.clients, control_link, v1::ROLE_CONTROL);
  admitted(w.clients, display_link, v1::ROLE_DISPLAY);
  SpeakHandler handler(w.queue, "", 1 << 20);
  Reply reply(control_link, 9);
  handler.handle(control, speak(9, "Held up, and heard all the same."), reply);
  const std::uint64_t id = only_answer(control_link, 9).result().speak().utterance();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // synthesis is ~1000x real time; the sink plays
  REQUIRE(run_until(w.io, [&] { return has_event(control_link, id, v1::UtteranceEvent::FINISHED); }));
  std::int64_t published = 0;
  int anchors = 0;
  for (const auto& m : display_link.received) {
    if (m.has_timeline() && m.timeline().utterance() == id) published = std::max(published, m.timeline().end());
    if (m.has_anchor() && m.anchor().utterance() == id) {
      ++anchors;
      INFO("anchor at sample " << m.anchor().position() << ", reason " << m.anchor().reason());
      CHECK(m.anchor().position() <= published);
      if (m.anchor().reason() == v1::ANCHOR_STARTED) CHECK(published > 0);
    }
  }
  CHECK(anchors >= 2);  // started and ended at least
}

TEST_CASE("Speak: the queue's limit, which an interrupting request does not count against") {
  QueueWorld w(1);
  FakeClientLink link(1);
  ServiceClient& client = admitted(w.clients, link, v1::ROLE_CONTROL);
  SpeakHandler handler(w.queue, "", 1 << 20);
  const auto ask = [&](const v1::Request& r) {
    Reply reply(link, r.id());
    handler.handle(client, r, reply);
  };
  ask(speak(1, "The first of two sentences is long enough to be playing still when the others arrive."));
  const std::uint64_t first = only_answer(link, 1).result().speak().utterance();
  ask(speak(2, "Second."));
  CHECK(error_of(link, 2) == v1::ERROR_QUEUE_FULL);
  v1::Request now = speak(3, "Now.");
  now.mutable_speak()->set_interrupt(true);
  ask(now);
  const std::uint64_t third = only_answer(link, 3).result().speak().utterance();
  REQUIRE(run_until(w.io, [&] { return has_event(link, first, v1::UtteranceEvent::CANCELLED); }));
  REQUIRE(run_until(w.io, [&] { return has_event(link, third, v1::UtteranceEvent::FINISHED); }));
  CHECK_FALSE(has_event(link, first, v1::UtteranceEvent::FINISHED));
}

TEST_CASE("Stop: what plays ends CANCELLED, and the Done comes first") {
  QueueWorld w;
  FakeClientLink link(1);
  ServiceClient& client = admitted(w.clients, link, v1::ROLE_CONTROL);
  SpeakHandler speak_handler(w.queue, "", 1 << 20);
  StopHandler stop_handler(w.queue);
  Reply r1(link, 1);
  speak_handler.handle(client, speak(1, "A sentence that would take a few seconds to say out loud."), r1);
  const std::uint64_t id = only_answer(link, 1).result().speak().utterance();
  REQUIRE(run_until(w.io, [&] { return has_event(link, id, v1::UtteranceEvent::STARTED); }));
  v1::Request stop = request(2);
  stop.mutable_stop();
  Reply r2(link, 2);
  stop_handler.handle(client, stop, r2);
  CHECK(only_answer(link, 2).result().has_done());
  REQUIRE(run_until(w.io, [&] { return has_event(link, id, v1::UtteranceEvent::CANCELLED); }));
  CHECK_FALSE(has_event(link, id, v1::UtteranceEvent::FINISHED));
}

TEST_CASE("Calibrate: clicks out of range are refused; clicks in range are queued like speech") {
  QueueWorld w;
  FakeClientLink link(1);
  ServiceClient& client = admitted(w.clients, link, v1::ROLE_CONTROL);
  ClickTrackOptions clicks;
  clicks.lead_in = std::chrono::milliseconds(0);
  CalibrateHandler handler(w.queue, clicks, w.log);
  CHECK(handler.permission() == RequestHandler::Permission::calibration);
  v1::Request too_many = request(1);
  too_many.mutable_calibrate()->set_clicks(clicks.max_clicks + 1);
  Reply r1(link, 1);
  handler.handle(client, too_many, r1);
  CHECK(error_of(link, 1) == v1::ERROR_INVALID_ARGUMENT);
  v1::Request two = request(2);
  two.mutable_calibrate()->set_clicks(2);
  two.mutable_calibrate()->set_interval_ms(200);
  Reply r2(link, 2);
  handler.handle(client, two, r2);
  const v1::Envelope accepted = only_answer(link, 2);
  REQUIRE(accepted.result().has_calibrate());
  const std::uint64_t id = accepted.result().calibrate().utterance();
  CHECK(run_until(w.io, [&] { return has_event(link, id, v1::UtteranceEvent::FINISHED); }));
}

TEST_CASE("the dispatcher: a hello first, then each request to its handler if the role allows it") {
  boost::asio::io_context io;
  VirtualSink sink(quick_sink());
  Logger log("test", LogLevel::off);
  ServiceOptions options;
  SpeechService service(io, test::shared_engine(), sink, log, options);
  service.start();

  FakeClientLink stranger(1);
  v1::Envelope not_hello;
  *not_hello.mutable_request() = request(1);
  not_hello.mutable_request()->mutable_get_status();
  service.on_message(stranger, not_hello);
  REQUIRE(stranger.received.size() == 1);
  CHECK(stranger.received[0].error().code() == v1::ERROR_BAD_MESSAGE);
  CHECK(stranger.closing);
  CHECK_FALSE(stranger.admitted);

  const auto hello = [](v1::Role role) {
    v1::Envelope e;
    e.mutable_hello()->set_protocol_version(protocol::kVersion);
    e.mutable_hello()->set_role(role);
    return e;
  };
  FakeClientLink display(2), control(3);
  service.on_message(display, hello(v1::ROLE_DISPLAY));
  service.on_message(control, hello(v1::ROLE_CONTROL));
  CHECK(display.admitted);
  CHECK(control.admitted);
  REQUIRE_FALSE(display.received.empty());
  CHECK(display.received[0].welcome().protocol_version() == protocol::kVersion);
  CHECK(display.uncounted >= 1);  // its join bundle: the expression at least
  CHECK(control.uncounted == 0);

  const auto send = [&](FakeClientLink& link, const v1::Request& r) {
    v1::Envelope e;
    *e.mutable_request() = r;
    service.on_message(link, e);
  };
  send(display, speak(10, "Not from a display."));
  CHECK(error_of(display, 10) == v1::ERROR_UNAUTHORIZED);
  v1::Request calibrate = request(11);
  calibrate.mutable_calibrate();
  send(display, calibrate);
  CHECK(error_of(display, 11) == v1::ERROR_UNAUTHORIZED);
  v1::Request status = request(12);
  status.mutable_get_status();
  send(display, status);
  // Three connections: the stranger's is not closed until its session says so.
  CHECK(only_answer(display, 12).result().status().connections() == 3);
  send(control, request(13));  // no action
  CHECK(error_of(control, 13) == v1::ERROR_BAD_MESSAGE);
  send(control, status);
  CHECK(only_answer(control, 12).result().has_status());
  service.on_message(control, hello(v1::ROLE_CONTROL));
  CHECK(control.received.back().error().code() == v1::ERROR_BAD_MESSAGE);

  service.on_disconnect(display);
  service.on_disconnect(stranger);
  CHECK(service.clients() == 1);
  service.stop();
  io.restart();
  io.poll();
}

TEST_CASE("Utterances: events of one instant go out in the order given, however many wait") {
  boost::asio::io_context io;
  Clients clients;
  FakeClientLink owner(1);
  admitted(clients, owner, v1::ROLE_CONTROL);
  Utterances utterances(io, clients);
  // A gapless queue: each utterance ends at the instant the next one starts. Scheduled
  // ahead, and some of them before earlier ones, as the engine's reports may come.
  const ServerTime base = server_now() + std::chrono::milliseconds(30);
  constexpr int kCount = 40;
  for (UtteranceId id = 1; id <= kCount; ++id) utterances.add(id, {id, 1}, 22050);
  for (UtteranceId id = 1; id <= kCount; ++id) {
    const ServerTime start = base + std::chrono::milliseconds((id - 1) % 4);
    utterances.started(id, start);
    utterances.end(id, v1::UtteranceEvent::FINISHED, start + std::chrono::milliseconds(1));
  }
  io.run_for(std::chrono::milliseconds(200));
  std::vector<std::pair<ServerTime, std::string>> sent;
  for (const auto& m : owner.received)
    if (m.has_utterance_event())
      sent.emplace_back(from_ns(m.utterance_event().server_time_ns()),
                        std::to_string(m.utterance_event().utterance()) + ":" +
                            v1::UtteranceEvent::Kind_Name(m.utterance_event().kind()));
  REQUIRE(sent.size() == 2 * kCount);
  // In time order, and at one time in the order they were given.
  std::vector<std::pair<ServerTime, std::string>> expected;
  for (UtteranceId id = 1; id <= kCount; ++id) {
    const ServerTime start = base + std::chrono::milliseconds((id - 1) % 4);
    expected.emplace_back(start, std::to_string(id) + ":STARTED");
    expected.emplace_back(start + std::chrono::milliseconds(1), std::to_string(id) + ":FINISHED");
  }
  std::stable_sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 0; i < sent.size(); ++i) {
    INFO("event " << i);
    CHECK(sent[i].second == expected[i].second);
  }
}

// A control client subscribed with words, and one utterance of one second whose timeline has
// `words` and `marks`: what the two tests of words and marks below share.
struct WordsAndMarks {
  boost::asio::io_context io;
  Clients clients;
  FakeClientLink owner{1};
  Utterances utterances{io, clients};

  WordsAndMarks(UtteranceId id, std::vector<WordSegment> words, std::vector<Mark> marks) {
    ServiceClient& client = admitted(clients, owner, v1::ROLE_CONTROL);
    client.subscribed = true;
    client.word_events = true;
    Utterance& u = utterances.add(id, {id, 1}, 22050);
    TimelineChunk chunk;
    chunk.end = 22050;
    chunk.final = true;
    chunk.phonemes.push_back({});
    chunk.phonemes.back().duration = 22050;
    chunk.words = std::move(words);
    chunk.marks = std::move(marks);
    u.timeline.append(chunk);
  }
  // "KIND word mark" of each event the client got.
  std::vector<std::string> sent() const {
    std::vector<std::string> out;
    for (const auto& m : owner.received)
      if (m.has_utterance_event()) {
        const auto& e = m.utterance_event();
        out.push_back(v1::UtteranceEvent::Kind_Name(e.kind()) + (e.word().empty() ? "" : " " + e.word()) +
                      (e.mark().empty() ? "" : " " + e.mark()));
      }
    return out;
  }
};

TEST_CASE("Utterances: words and marks not yet reported go out before FINISHED, a mark on the last sample included") {
  // "end" after the last word, on the utterance's last sample.
  WordsAndMarks w(7, {{"hello", 0, 5, 1000, 8000}, {"there", 6, 5, 11000, 9000}}, {{"middle", 11000}, {"end", 22050}});
  w.utterances.started(7, server_now());
  w.io.poll();
  // Only the first word was seen heard by the time the end is read (a late poll, or a mark
  // on the very last sample, which no reading before the end reaches).
  w.utterances.report_heard(7, 5000, server_now());
  w.utterances.end(7, v1::UtteranceEvent::FINISHED, server_now());
  w.io.poll();
  CHECK(w.sent() == std::vector<std::string>{"STARTED", "WORD hello", "MARK middle", "WORD there", "MARK end", "FINISHED"});
}

TEST_CASE("Utterances: a word on the first sample never goes out before STARTED") {
  WordsAndMarks w(3, {{"Hello", 0, 5, 0, 8000}}, {});  // eSpeak NG's first word starts at sample 0
  // STARTED is due 20 ms from now; the clock's reading is already a fraction of a sample in.
  w.utterances.started(3, server_now() + std::chrono::milliseconds(20));
  w.utterances.report_heard(3, 0.5, server_now());
  w.io.run_for(std::chrono::milliseconds(100));
  CHECK(w.sent() == std::vector<std::string>{"STARTED", "WORD Hello"});
}
