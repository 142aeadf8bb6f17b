// avspeechd over real TCP on loopback, on the virtual sink: handshake, clock, timelines
// and anchors for displays, control requests, JSON beside binary, and bad input.
// ctest-labels: server
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <random>
#include <thread>

#include "client/net/server_connection.hpp"
#include "common/protocol_constants.hpp"
#include "common/timeline_proto.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/client_options.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
using test::ServerProcess;

namespace {

ServerConnection::Options as(v1::Role role, WireFormat format = WireFormat::binary, std::string token = {}) {
  return test::client_options(role, "test", format, std::move(token));
}

v1::Request speak_request(const std::string& text, bool interrupt = false) {
  v1::Request r;
  r.mutable_speak()->set_text(text);
  r.mutable_speak()->set_interrupt(interrupt);
  return r;
}

// Reads messages until `done` says so or the time is up; returns everything read.
std::vector<v1::Envelope> read_until(ServerConnection& c, std::chrono::milliseconds limit,
                                     const std::function<bool(const v1::Envelope&)>& done) {
  std::vector<v1::Envelope> out;
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    auto m = c.receive(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
    if (!m) break;
    out.push_back(*m);
    if (done(*m)) break;
  }
  return out;
}

bool is_anchor(const v1::Envelope& e, std::uint64_t utterance, v1::AnchorReason reason) {
  return e.has_anchor() && e.anchor().utterance() == utterance && e.anchor().reason() == reason;
}

std::vector<v1::TimelineChunk> chunks_of(const std::vector<v1::Envelope>& messages, std::uint64_t utterance) {
  std::vector<v1::TimelineChunk> out;
  for (const auto& m : messages)
    if (m.has_timeline() && m.timeline().utterance() == utterance) out.push_back(m.timeline());
  return out;
}

std::uint64_t speak(ServerConnection& control, const std::string& text, bool interrupt = false) {
  const auto id = control.send(speak_request(text, interrupt));
  const auto answer = control.await_answer(id, 5s);
  REQUIRE(answer.has_result());
  return answer.result().speak().utterance();
}

}  // namespace

TEST_CASE("the handshake: a welcome with version, sample rate and status; a wrong version is refused") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  CHECK(display.welcome().protocol_version() == 1);
  CHECK(display.welcome().sample_rate() == 22050);
  CHECK(display.welcome().status().state() == v1::PLAYBACK_STOPPED);
  CHECK(display.welcome().status().audio_output().find("virtual sink") != std::string::npos);

  ServerConnection old(server.address(), [] {
    auto o = as(v1::ROLE_CONTROL);
    o.say_hello = false;
    return o;
  }());
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(7);
  hello.mutable_hello()->set_role(v1::ROLE_CONTROL);
  old.send(hello);
  const auto answer = old.receive(2s);
  REQUIRE(answer);
  REQUIRE(answer->has_error());
  CHECK(answer->error().code() == v1::ERROR_VERSION_MISMATCH);
  CHECK_THROWS(old.receive(2s));  // and the server closed the connection
}

TEST_CASE("hello comes first, and displays may not control the speech") {
  ServerProcess server;
  ServerConnection rude(server.address(), [] {
    auto o = as(v1::ROLE_CONTROL);
    o.say_hello = false;
    return o;
  }());
  v1::Envelope request;
  request.mutable_request()->mutable_get_status();
  rude.send(request);
  const auto answer = rude.receive(2s);
  REQUIRE(answer);
  CHECK(answer->error().code() == v1::ERROR_BAD_MESSAGE);

  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  const auto id = display.send(speak_request("hello"));
  const auto refused = display.await_answer(id, 2s);
  CHECK(refused.error().code() == v1::ERROR_UNAUTHORIZED);
  v1::Request status;
  status.mutable_get_status();
  CHECK(display.await_answer(display.send(status), 2s).has_result());
}

TEST_CASE("an access token guards control; displays may join without it") {
  ServerProcess server({"--token", "sesame"});
  CHECK_THROWS_WITH(ServerConnection(server.address(), as(v1::ROLE_CONTROL)), Catch::Contains("needs an access token"));
  CHECK_THROWS_WITH(ServerConnection(server.address(), as(v1::ROLE_CONTROL, WireFormat::binary, "wrong")),
                    Catch::Contains("wrong access token"));
  CHECK_NOTHROW(ServerConnection(server.address(), as(v1::ROLE_CONTROL, WireFormat::binary, "sesame")));
  CHECK_NOTHROW(ServerConnection(server.address(), as(v1::ROLE_DISPLAY)));

  ServerProcess strict({"--token", "sesame", "--displays-without-token", "false"});
  CHECK_THROWS(ServerConnection(strict.address(), as(v1::ROLE_DISPLAY)));
}

TEST_CASE("the clock estimate on loopback is within 0.5 ms of the truth") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ClockEstimator estimator;
  for (int i = 0; i < 16; ++i) {
    if (auto sample = display.exchange_clock(2s)) estimator.add(*sample);
    std::this_thread::sleep_for(estimator.next_interval());
  }
  REQUIRE(estimator.ready());
  const std::int64_t now = to_ns(server_now());
  const std::int64_t error = estimator.to_server(now) - now;  // same machine, same steady clock: truth is 0
  std::printf("loopback: offset estimate %+.3f us, bound %.3f us, min round trip %.3f us\n", error / 1e3,
              estimator.error_bound(now) / 1e3, estimator.min_delay_ns() / 1e3);
  CHECK(test::below("loopback: |clock offset estimate|", std::llabs(error) / 1e3, 500, "us"));
  CHECK(std::llabs(error) <= estimator.error_bound(now));
}

TEST_CASE("two displays receive identical timelines; every chunk arrives before its audio is due") {
  ServerProcess server;
  ServerConnection a(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection b(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  const auto utterance = speak(control, "The quick brown fox jumps over the lazy dog. Is it raining? Yes, it is.");

  // Arrival times on this machine's steady clock, which is the server's.
  std::vector<std::pair<v1::TimelineChunk, std::int64_t>> arrivals;
  std::optional<v1::AudioAnchor> started;
  const auto on_a = read_until(a, 20s, [&](const v1::Envelope& e) {
    if (e.has_timeline() && e.timeline().utterance() == utterance) arrivals.emplace_back(e.timeline(), to_ns(server_now()));
    if (is_anchor(e, utterance, v1::ANCHOR_STARTED)) started = e.anchor();
    return is_anchor(e, utterance, v1::ANCHOR_ENDED);
  });
  const auto on_b = read_until(b, 20s, [&](const v1::Envelope& e) { return is_anchor(e, utterance, v1::ANCHOR_ENDED); });
  const auto chunks_a = chunks_of(on_a, utterance), chunks_b = chunks_of(on_b, utterance);
  REQUIRE(chunks_a.size() >= 3);
  REQUIRE(chunks_a.size() == chunks_b.size());
  for (std::size_t i = 0; i < chunks_a.size(); ++i) CHECK(chunks_a[i].SerializeAsString() == chunks_b[i].SerializeAsString());
  CHECK(chunks_a.back().final());

  // The timeline the display assembles is valid and covers the utterance.
  UtteranceTimeline timeline(utterance, 22050);
  for (const auto& c : chunks_a) timeline.append(from_proto(c));
  CHECK(timeline.finished());
  CHECK(timeline.sentences().size() == 3);
  CHECK(timeline.sentences()[1].question);

  REQUIRE(started);
  for (const auto& [chunk, arrival] : arrivals) {
    const double seconds = static_cast<double>(chunk.begin() - started->position()) * 1000.0 /
                           static_cast<double>(started->rate_millihertz());
    const std::int64_t due = started->server_time_ns() + static_cast<std::int64_t>(seconds * 1e9);
    INFO("chunk [" << chunk.begin() << ", " << chunk.end() << ") arrived " << (due - arrival) / 1e6 << " ms before its audio");
    CHECK(arrival < due);
  }
}

TEST_CASE("a display that joins mid-utterance gets its timeline so far and the latest anchor at once") {
  ServerProcess server;
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  const auto utterance = speak(control, test::kParagraph);
  std::this_thread::sleep_for(1500ms);
  ServerConnection late(server.address(), as(v1::ROLE_DISPLAY));
  // What came with the welcome, before any new audio could be due.
  std::vector<v1::Envelope> first;
  while (auto m = late.receive(100ms)) {
    first.push_back(*m);
    if (first.size() > 20) break;
  }
  const auto chunks = chunks_of(first, utterance);
  REQUIRE_FALSE(chunks.empty());
  CHECK(chunks.front().begin() == 0);
  CHECK(chunks.front().end() > 22050 * 2);  // synthesis runs seconds ahead of playback
  const bool has_playing_anchor = std::any_of(first.begin(), first.end(), [&](const v1::Envelope& e) {
    return e.has_anchor() && e.anchor().utterance() == utterance && e.anchor().state() == v1::PLAYBACK_PLAYING;
  });
  CHECK(has_playing_anchor);
  // The timeline it has covers what is heard now.
  UtteranceTimeline timeline(utterance, 22050);
  timeline.append(from_proto(chunks.front()));
  CHECK(timeline.phoneme_index_at(22050 * 3 / 2).has_value());
}

TEST_CASE("queue, interrupt, pause, resume and stop, as the anchors tell") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  v1::Request subscribe;
  subscribe.mutable_subscribe();
  control.await_answer(control.send(subscribe), 2s);

  SECTION("a second utterance waits for the first") {
    const auto first = speak(control, "One, two.");
    const auto id = control.send(speak_request("Three."));
    const auto answer = control.await_answer(id, 2s);
    const auto second = answer.result().speak().utterance();
    CHECK(answer.result().speak().queue_position() == 1);
    std::vector<std::pair<std::uint64_t, v1::AnchorReason>> order;
    read_until(display, 15s, [&](const v1::Envelope& e) {
      if (e.has_anchor() && e.anchor().reason() != v1::ANCHOR_PERIODIC)
        order.emplace_back(e.anchor().utterance(), e.anchor().reason());
      return is_anchor(e, second, v1::ANCHOR_ENDED);
    });
    using P = std::pair<std::uint64_t, v1::AnchorReason>;
    CHECK(order == std::vector<P>{{first, v1::ANCHOR_STARTED}, {first, v1::ANCHOR_ENDED}, {second, v1::ANCHOR_STARTED},
                                  {second, v1::ANCHOR_ENDED}});
  }
  SECTION("interrupt stops the current utterance and speaks at once") {
    const auto first = speak(control, test::kParagraph);
    read_until(display, 5s, [&](const v1::Envelope& e) { return is_anchor(e, first, v1::ANCHOR_STARTED); });
    std::this_thread::sleep_for(500ms);
    const auto second = speak(control, "Sorry to interrupt.", true);
    bool stopped = false;
    read_until(display, 10s, [&](const v1::Envelope& e) {
      if (is_anchor(e, first, v1::ANCHOR_STOPPED)) stopped = true;
      return is_anchor(e, second, v1::ANCHOR_STARTED);
    });
    CHECK(stopped);
    const auto events = read_until(control, 3s, [&](const v1::Envelope& e) {
      return e.has_utterance_event() && e.utterance_event().utterance() == first &&
             e.utterance_event().kind() == v1::UtteranceEvent::CANCELLED;
    });
    CHECK_FALSE(events.empty());
  }
  SECTION("pause holds the position, resume goes on from it, stop ends it") {
    const auto u = speak(control, test::kParagraph);
    read_until(display, 5s, [&](const v1::Envelope& e) { return is_anchor(e, u, v1::ANCHOR_STARTED); });
    std::this_thread::sleep_for(700ms);
    v1::Request pause;
    pause.mutable_pause();
    control.await_answer(control.send(pause), 2s);
    std::optional<v1::AudioAnchor> paused;
    read_until(display, 3s, [&](const v1::Envelope& e) {
      if (is_anchor(e, u, v1::ANCHOR_PAUSED)) paused = e.anchor();
      return paused.has_value();
    });
    REQUIRE(paused);
    CHECK(paused->state() == v1::PLAYBACK_PAUSED);
    CHECK(paused->position() > 22050 / 2);
    v1::Request status;
    status.mutable_get_status();
    CHECK(control.await_answer(control.send(status), 2s).result().status().state() == v1::PLAYBACK_PAUSED);
    std::this_thread::sleep_for(500ms);
    v1::Request resume;
    resume.mutable_resume();
    control.await_answer(control.send(resume), 2s);
    // At once, not only once the audio thread has played on (its anchor, below).
    CHECK(control.await_answer(control.send(status), 2s).result().status().state() == v1::PLAYBACK_PLAYING);
    std::optional<v1::AudioAnchor> resumed;
    read_until(display, 3s, [&](const v1::Envelope& e) {
      if (is_anchor(e, u, v1::ANCHOR_RESUMED)) resumed = e.anchor();
      return resumed.has_value();
    });
    REQUIRE(resumed);
    CHECK(resumed->position() == paused->position());
    CHECK(resumed->server_time_ns() - paused->server_time_ns() >= 400'000'000);
    v1::Request stop;
    stop.mutable_stop();
    control.await_answer(control.send(stop), 2s);
    const auto after = read_until(display, 3s, [&](const v1::Envelope& e) { return is_anchor(e, u, v1::ANCHOR_STOPPED); });
    CHECK(is_anchor(after.back(), u, v1::ANCHOR_STOPPED));
  }
}

TEST_CASE("JSON and binary clients side by side see the same speech") {
  ServerProcess server;
  ServerConnection binary(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection json(server.address(), as(v1::ROLE_DISPLAY, WireFormat::json));
  ServerConnection json_control(server.address(), as(v1::ROLE_CONTROL, WireFormat::json));
  CHECK(json.welcome().sample_rate() == 22050);
  const auto u = speak(json_control, "Plain text from a shell script.");
  const auto from_binary = read_until(binary, 10s, [&](const v1::Envelope& e) { return is_anchor(e, u, v1::ANCHOR_ENDED); });
  const auto from_json = read_until(json, 10s, [&](const v1::Envelope& e) { return is_anchor(e, u, v1::ANCHOR_ENDED); });
  const auto a = chunks_of(from_binary, u), b = chunks_of(from_json, u);
  REQUIRE_FALSE(a.empty());
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i].SerializeAsString() == b[i].SerializeAsString());
}

TEST_CASE("bad input on one connection never disturbs another client") {
  ServerProcess server({"--max-queue-kb", "256", "--max-message-kb", "64", "--max-text-kb", "16"});
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  speak(control, test::kParagraph);

  // The victim: a display exchanging clock messages every 20 ms through all of it.
  std::atomic<bool> done{false};
  std::atomic<int> answered{0}, unanswered{0};
  std::atomic<std::int64_t> worst_round_trip{0}, longest_anchor_gap{0};
  std::thread victim([&] {
    ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
    std::int64_t last_anchor = to_ns(server_now());
    const auto on_other = [&](const v1::Envelope& e) {
      if (!e.has_anchor()) return;
      const std::int64_t now = to_ns(server_now());
      longest_anchor_gap = std::max<std::int64_t>(longest_anchor_gap, now - last_anchor);
      last_anchor = now;
    };
    while (!done) {
      if (auto s = display.exchange_clock(2s, on_other)) {
        ++answered;
        worst_round_trip = std::max<std::int64_t>(worst_round_trip, s->t4 - s->t1);
      } else {
        ++unanswered;
      }
      std::this_thread::sleep_for(20ms);
    }
  });

  const auto raw_client = [&] {
    auto o = as(v1::ROLE_CONTROL);
    o.say_hello = false;
    return ServerConnection(server.address(), o);
  };
  const auto expect_error_or_close = [](ServerConnection& c, std::optional<v1::ErrorCode> code) {
    try {
      const auto m = c.receive(3s);
      REQUIRE(m);
      REQUIRE(m->has_error());
      if (code) CHECK(m->error().code() == *code);
    } catch (const std::runtime_error&) {
      // closed without a word: also fine for garbage
    }
  };

  SECTION("all of it, one after the other") {
    {  // a length prefix of 2^40
      auto c = raw_client();
      c.send_raw(std::string("\x80\x80\x80\x80\x80\x20", 6));
      expect_error_or_close(c, v1::ERROR_TOO_LARGE);
    }
    {  // random bytes
      auto c = raw_client();
      std::mt19937 random(42);
      std::string noise(4096, '\0');
      for (auto& ch : noise) ch = static_cast<char>(random());
      noise[0] = '\x05';  // binary framing, a small first frame
      c.send_raw(noise);
      expect_error_or_close(c, std::nullopt);
    }
    {  // a truncated message, then the client vanishes
      auto c = raw_client();
      c.send_raw(std::string("\x40\x0a\x05hel", 6));
    }
    {  // unknown fields are skipped: the request is served
      ServerConnection c(server.address(), as(v1::ROLE_CONTROL));
      v1::Envelope e;
      e.mutable_request()->set_id(77);
      e.mutable_request()->mutable_get_status();
      e.mutable_request()->GetReflection()->MutableUnknownFields(e.mutable_request())->AddVarint(999, 1);
      c.send(e);
      const auto answer = c.await_answer(77, 3s);
      CHECK(answer.has_result());
    }
    {  // invalid UTF-8 in a string, binary and JSON
      ServerConnection c(server.address(), as(v1::ROLE_CONTROL));
      v1::Envelope e;
      e.mutable_request()->set_id(5);
      e.mutable_request()->mutable_speak();
      std::string bytes = encode_frame(e, WireFormat::binary);
      // Append field 1 (text) of Speak by hand: protobuf refuses to write invalid UTF-8 itself.
      v1::Speak s;
      s.set_text("XXXX");
      v1::Request r;
      r.set_id(5);
      *r.mutable_speak() = s;
      v1::Envelope with_text;
      *with_text.mutable_request() = r;
      std::string frame = encode_frame(with_text, WireFormat::binary);
      const auto at = frame.find("XXXX");
      frame.replace(at, 4, "\xff\xfe\xfd\xfc");
      c.send_raw(frame);
      expect_error_or_close(c, v1::ERROR_INVALID_ARGUMENT);  // of request 5 (test_hostile_clients checks the id)
      ServerConnection j(server.address(), as(v1::ROLE_CONTROL, WireFormat::json));
      j.send_raw("{\"request\":{\"id\":\"6\",\"speak\":{\"text\":\"\xff\xfe\"}}}\n");
      expect_error_or_close(j, std::nullopt);
    }
    {  // an over-long text
      ServerConnection c(server.address(), as(v1::ROLE_CONTROL));
      const auto id = c.send(speak_request(std::string(20000, 'a')));
      const auto answer = c.await_answer(id, 3s);
      CHECK(answer.error().code() == v1::ERROR_INVALID_ARGUMENT);
      CHECK_THAT(answer.error().message(), Catch::Contains("limit"));
    }
    {  // a client that asks for much and reads nothing for a while: its requests wait (the server
       // stops reading them past 64 KiB of unread answers), and once it reads it loses nothing
      ServerConnection c(server.address(), as(v1::ROLE_CONTROL));
      v1::Request voices;
      voices.mutable_list_voices();
      for (int i = 0; i < 400; ++i) c.send(voices);
      std::this_thread::sleep_for(1s);
      int answers = 0;
      read_until(c, 20s, [&](const v1::Envelope& e) { return e.has_result() && ++answers == 400; });
      CHECK(answers == 400);
    }
  }
  std::this_thread::sleep_for(1500ms);
  done = true;
  victim.join();
  std::printf("victim: %d clock replies, %d lost, worst round trip %.3f ms, longest gap between anchors %.3f ms\n",
              answered.load(), unanswered.load(), worst_round_trip / 1e6, longest_anchor_gap / 1e6);
  CHECK(unanswered == 0);
  CHECK(answered > 50);
  // never stalled behind the others; anchors at least once a second, throughout
  CHECK(test::below("flooded server: worst clock round trip of a victim", worst_round_trip / 1e6, 250, "ms"));
  CHECK(test::below("flooded server: longest gap between anchors", longest_anchor_gap / 1e6, 1500, "ms"));
}

TEST_CASE("the connection limit is enforced with a clear error; SIGTERM shuts down cleanly") {
  ServerProcess server({"--max-connections", "2"});
  ServerConnection one(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection two(server.address(), as(v1::ROLE_DISPLAY));
  CHECK_THROWS_WITH(ServerConnection(server.address(), as(v1::ROLE_DISPLAY)), Catch::Contains("connections"));
  CHECK(server.terminate() == 0);
}

TEST_CASE("a config file takes the command line's option names") {
  const std::string path = "/tmp/avspeechd-test-" + std::to_string(getpid()) + ".conf";
  {
    std::ofstream config(path);
    config << "# a kiosk\nname = kiosk-7\nmax-connections = 1\n";
  }
  ServerProcess server({"--config", path});
  ServerConnection one(server.address(), as(v1::ROLE_DISPLAY));
  CHECK(one.welcome().server_name() == "kiosk-7");
  CHECK_THROWS_WITH(ServerConnection(server.address(), as(v1::ROLE_DISPLAY)), Catch::Contains("connections"));
  std::remove(path.c_str());
}

TEST_CASE("the example config in deploy/ parses") {
  ServerProcess server({"--config", std::string(AVSPEECH_SOURCE_DATA_DIR) + "/../deploy/avspeechd.conf"});
  ServerConnection one(server.address(), as(v1::ROLE_DISPLAY));
  CHECK(one.welcome().server_name() == "avspeechd");
}

TEST_CASE("stop cancels what is queued too, and the stopped anchor names the sample reached") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  const auto playing = speak(control, "This sentence is long enough to be stopped half way through its words.");
  const auto queued = speak(control, "And this one waits.");
  read_until(display, 5s, [&](const v1::Envelope& e) { return is_anchor(e, playing, v1::ANCHOR_STARTED); });
  std::this_thread::sleep_for(800ms);
  v1::Request stop;
  stop.mutable_stop();
  control.await_answer(control.send(stop), 2s);
  std::optional<v1::AudioAnchor> stopped;
  read_until(display, 3s, [&](const v1::Envelope& e) {
    if (is_anchor(e, playing, v1::ANCHOR_STOPPED)) stopped = e.anchor();
    return stopped.has_value();
  });
  REQUIRE(stopped);
  CHECK(stopped->position() > 22050 / 2);       // about 0.8 s were heard ...
  CHECK(stopped->position() < 22050 * 3 / 2);  // ... not everything buffered
  bool queued_cancelled = false;
  read_until(control, 3s, [&](const v1::Envelope& e) {
    queued_cancelled = e.has_utterance_event() && e.utterance_event().utterance() == queued &&
                       e.utterance_event().kind() == v1::UtteranceEvent::CANCELLED;
    return queued_cancelled;
  });
  CHECK(queued_cancelled);
  v1::Request status;
  status.mutable_get_status();
  CHECK(control.await_answer(control.send(status), 2s).result().status().queued_utterances() == 0);
}

TEST_CASE("framing: a binary first frame of 123 bytes is not taken for JSON; JSON refuses unknown names") {
  ServerProcess server;
  ServerConnection binary(server.address(), [] {
    auto o = as(v1::ROLE_CONTROL);
    o.say_hello = false;
    return o;
  }());
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(protocol::kVersion);
  hello.mutable_hello()->set_role(v1::ROLE_CONTROL);
  hello.mutable_hello()->set_client_name("x");
  const std::size_t base = hello.ByteSizeLong();
  hello.mutable_hello()->set_client_name(std::string(1 + 123 - base, 'x'));
  REQUIRE(hello.ByteSizeLong() == 123);
  binary.send(hello);
  const auto welcome = binary.receive(2s);
  REQUIRE(welcome);
  INFO(welcome->DebugString());
  CHECK(welcome->has_welcome());

  ServerConnection json(server.address(), as(v1::ROLE_CONTROL, WireFormat::json));
  json.send_raw("{\"request\":{\"id\":\"3\",\"setExpression\":{\"emotion\":\"EMOTION_BOGUS\"}}}\n");
  const auto answer = json.receive(2s);
  REQUIRE(answer);
  REQUIRE(answer->has_error());
  CHECK(answer->error().code() == v1::ERROR_BAD_MESSAGE);
}

TEST_CASE("--max-text-kb above 1024 lets a text longer than 1 MiB be spoken, and still refuses one over it") {
  ServerProcess server({"--max-text-kb", "1536"});
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  std::string text;
  while (text.size() < (1u << 20) + (1u << 18)) text += std::string(test::kParagraph) + " ";  // 1.25 MiB
  const auto accepted = control.await_answer(control.send(speak_request(text)), 30s);
  INFO(accepted.DebugString().substr(0, 300));
  REQUIRE(accepted.has_result());
  CHECK(accepted.result().has_speak());
  v1::Request stop;
  stop.mutable_stop();
  CHECK(control.await_answer(control.send(stop), 30s).result().has_done());

  text.resize(1536 * 1024 + 1, 'a');
  const auto refused = control.await_answer(control.send(speak_request(text)), 30s);
  REQUIRE(refused.has_error());
  CHECK(refused.error().code() == v1::ERROR_INVALID_ARGUMENT);
  CHECK(refused.error().message() == "text is " + std::to_string(text.size()) + " bytes; the limit is " +
                                         std::to_string(1536 * 1024));
}
