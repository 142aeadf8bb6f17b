// A Stop that names an utterance (Stop.utterance): that one alone is cancelled, wherever it
// is (playing, waiting in the sink behind another, still being written), and what plays or
// waits besides it goes on: the renderer drops only its samples, and over TCP only it ends
// CANCELLED while another client's speech is heard to its end.
// ctest-labels: audio;server
#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <thread>
#include <vector>

#include "client/net/server_connection.hpp"
#include "common/speech_engine/audio/audio_renderer.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;

namespace {

constexpr int kRate = 22050;
constexpr double kFrameNs = 1e9 / kRate;

// Renders `frames` device frames; returns them, and appends the events it reported.
struct Playing {
  AudioRenderer renderer{kRate, 1 << 16};
  std::int64_t frame = 0;
  std::vector<PlaybackEvent> events;

  std::vector<std::int16_t> render(std::size_t frames) {
    std::vector<std::int16_t> out(frames);
    renderer.render(out, 1'000'000'000 + std::llround(static_cast<double>(frame) * kFrameNs), kFrameNs);
    frame += static_cast<std::int64_t>(frames);
    while (const PlaybackEvent* e = renderer.events().peek()) {
      if (e->kind != PlaybackEvent::Kind::periodic) events.push_back(*e);
      renderer.events().pop();
    }
    return out;
  }
  void utterance(UtteranceId id, std::int16_t value, std::size_t samples, bool end = true) {
    REQUIRE(renderer.begin_utterance(id));
    more(value, samples);
    if (end) REQUIRE(renderer.end_utterance(id));
  }
  void more(std::int16_t value, std::size_t samples) {
    const std::vector<std::int16_t> s(samples, value);
    REQUIRE(renderer.write(s) == samples);
  }
  // How many of each event kind utterance `id` had.
  std::map<PlaybackEvent::Kind, int> kinds(UtteranceId id) const {
    std::map<PlaybackEvent::Kind, int> n;
    for (const auto& e : events)
      if (e.utterance == id) ++n[e.kind];
    return n;
  }
};

std::size_t count(const std::vector<std::int16_t>& v, std::int16_t value) {
  return static_cast<std::size_t>(std::count(v.begin(), v.end(), value));
}

}  // namespace

TEST_CASE("the renderer drops the playing utterance it is told to, and the next one follows at once") {
  Playing p;
  p.utterance(1, 100, 4000);
  p.utterance(2, 200, 1000);
  const auto first = p.render(500);
  CHECK(count(first, 100) == 500);
  REQUIRE(p.renderer.discard(1));
  const auto next = p.render(2000);
  CHECK(count(next, 100) == 0);            // none of the rest of 1
  CHECK(count(next, 200) == 1000);         // 2 whole, from the first frame on
  CHECK(next.front() == 200);
  CHECK(count(next, 0) == 1000);           // then silence
  const auto one = p.kinds(1);
  CHECK(one.at(PlaybackEvent::Kind::started) == 1);
  CHECK(one.at(PlaybackEvent::Kind::stopped) == 1);
  CHECK(one.count(PlaybackEvent::Kind::ended) == 0);
  for (const auto& e : p.events)
    if (e.utterance == 1 && e.kind == PlaybackEvent::Kind::stopped) CHECK(e.position == 500);  // the sample reached
  const auto two = p.kinds(2);
  CHECK(two.at(PlaybackEvent::Kind::started) == 1);
  CHECK(two.at(PlaybackEvent::Kind::ended) == 1);
}

TEST_CASE("an utterance dropped while it waits behind another never starts, and the one before plays to its end") {
  Playing p;
  p.utterance(1, 100, 1500);
  p.utterance(2, 200, 1500);
  p.utterance(3, 300, 500);
  p.render(200);
  REQUIRE(p.renderer.discard(2));
  const auto rest = p.render(3000);
  CHECK(count(rest, 100) == 1300);
  CHECK(count(rest, 200) == 0);
  CHECK(count(rest, 300) == 500);
  CHECK(rest[1300] == 300);  // 3 right after 1
  CHECK(p.kinds(1).at(PlaybackEvent::Kind::ended) == 1);
  CHECK(p.kinds(2).empty());  // no event at all: it was never heard
  CHECK(p.kinds(3).at(PlaybackEvent::Kind::ended) == 1);
}

TEST_CASE("an utterance dropped before the rest of it is written loses what comes later too") {
  Playing p;
  p.utterance(1, 100, 800, false);  // still being synthesized
  p.render(300);
  REQUIRE(p.renderer.discard(1));
  CHECK(count(p.render(600), 0) == 600);  // its 500 left are gone: silence
  p.more(100, 700);  // the engine's last chunk before its cancel took effect
  REQUIRE(p.renderer.end_utterance(1));
  p.utterance(2, 200, 400);
  const auto after = p.render(1000);
  CHECK(count(after, 100) == 0);
  CHECK(count(after, 200) == 400);
  CHECK(after.front() == 200);
  CHECK(p.kinds(1).at(PlaybackEvent::Kind::stopped) == 1);
  CHECK(p.kinds(2).at(PlaybackEvent::Kind::ended) == 1);
}

TEST_CASE("a Stop naming another's utterance ends it alone; a Stop naming none ends everything") {
  test::ServerProcess server;
  ServerConnection a(server.address(), {}), b(server.address(), {});
  for (ServerConnection* c : {&a, &b}) {  // each hears its own utterances' events
    v1::Request subscribe;
    subscribe.mutable_subscribe();
    c->await_answer(c->send(subscribe), std::chrono::seconds(5));
  }
  const auto speak = [](ServerConnection& c, const std::string& text) {
    v1::Request r;
    r.mutable_speak()->set_text(text);
    const auto answer = c.await_answer(c.send(r), std::chrono::seconds(5));
    REQUIRE(answer.has_result());
    return answer.result().speak().utterance();
  };
  // Waits for utterance `id`'s end event on `c`; returns its kind.
  const auto end_of = [](ServerConnection& c, std::uint64_t id) {
    for (;;) {
      const auto m = c.receive(std::chrono::seconds(20));
      REQUIRE(m);
      if (!m->has_utterance_event() || m->utterance_event().utterance() != id) continue;
      const auto kind = m->utterance_event().kind();
      if (kind == v1::UtteranceEvent::FINISHED || kind == v1::UtteranceEvent::CANCELLED ||
          kind == v1::UtteranceEvent::FAILED)
        return kind;
    }
  };
  const auto stop = [](ServerConnection& c, std::uint64_t id) {
    v1::Request r;
    r.mutable_stop()->set_utterance(id);
    const auto answer = c.await_answer(c.send(r), std::chrono::seconds(5));
    CHECK(answer.has_result());
    CHECK(answer.result().has_done());
  };

  SECTION("the one playing: the one queued behind it is heard") {
    const auto long_one = speak(a, "This sentence is long enough to be stopped while it plays, well before its end.");
    const auto short_one = speak(b, "And then this one.");
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    stop(b, long_one);
    CHECK(end_of(a, long_one) == v1::UtteranceEvent::CANCELLED);
    CHECK(end_of(b, short_one) == v1::UtteranceEvent::FINISHED);
  }
  SECTION("the one queued: the one playing goes on to its end") {
    const auto playing = speak(a, "Short and heard whole.");
    const auto queued = speak(b, "This one is stopped before its turn comes.");
    stop(b, queued);
    CHECK(end_of(b, queued) == v1::UtteranceEvent::CANCELLED);
    CHECK(end_of(a, playing) == v1::UtteranceEvent::FINISHED);
  }
  SECTION("one over, or never known: nothing to stop, and the others go on") {
    const auto playing = speak(a, "Still heard.");
    stop(b, playing + 1000);
    CHECK(end_of(a, playing) == v1::UtteranceEvent::FINISHED);
  }
  SECTION("no utterance named: both end") {
    const auto first = speak(a, "This sentence is long enough to be stopped while it plays, well before its end.");
    const auto second = speak(b, "And this one waits.");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stop(b, 0);
    CHECK(end_of(a, first) == v1::UtteranceEvent::CANCELLED);
    CHECK(end_of(b, second) == v1::UtteranceEvent::CANCELLED);
  }
}
