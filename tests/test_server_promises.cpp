// What docs/protocol.md promises and a client written from it relies on, over real TCP: the
// status right after Stop, the configurable default voice, mark events for control clients,
// and a clean start of SSML-heavy utterances (no underrun).
// ctest-labels: server
#include <catch2/catch.hpp>

#include <thread>

#include "client/net/server_connection.hpp"
#include "tests/support/client_options.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
using test::ServerProcess;

namespace {

ServerConnection::Options as(v1::Role role) { return test::client_options(role, "promises"); }

v1::Result answer(ServerConnection& c, const std::function<void(v1::Request&)>& fill,
                  const std::function<void(const v1::Envelope&)>& on_other = {}) {
  v1::Request r;
  fill(r);
  const auto a = c.await_answer(c.send(r), 5s, on_other);
  REQUIRE(a.has_result());
  return a.result();
}

std::uint64_t speak(ServerConnection& c, const std::string& text, const std::string& voice = {}, bool ssml = false) {
  return answer(c, [&](v1::Request& r) {
           r.mutable_speak()->set_text(text);
           r.mutable_speak()->set_voice(voice);
           r.mutable_speak()->set_ssml(ssml);
         }).speak().utterance();
}

// The phonemes of an utterance, as a display receives them.
std::string phonemes_of(ServerConnection& display, std::uint64_t utterance) {
  std::string ipa;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto m = display.receive(1s);
    if (!m || !m->has_timeline() || m->timeline().utterance() != utterance) continue;
    for (const auto& p : m->timeline().phonemes()) ipa += p.ipa() + " ";
    if (m->timeline().final()) break;
  }
  return ipa;
}

}  // namespace

TEST_CASE("GetStatus right after Stop says stopped, with nothing queued") {
  ServerProcess server;
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  answer(control, [](v1::Request& r) { r.mutable_subscribe(); });
  const auto first = speak(control, test::kParagraph);
  speak(control, "And then another sentence.");
  speak(control, "And a third one.");
  // Wait until it is heard.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  bool started = false;
  while (!started && std::chrono::steady_clock::now() < deadline) {
    const auto m = control.receive(1s);
    started = m && m->has_utterance_event() && m->utterance_event().kind() == v1::UtteranceEvent::STARTED &&
              m->utterance_event().utterance() == first;
  }
  REQUIRE(started);
  answer(control, [](v1::Request& r) { r.mutable_stop(); });
  const auto status = answer(control, [](v1::Request& r) { r.mutable_get_status(); }).status();
  CHECK(status.state() == v1::PLAYBACK_STOPPED);
  CHECK(status.current_utterance() == 0);
  CHECK(status.queued_utterances() == 0);
}

TEST_CASE("the default voice is configurable and checked at start") {
  ServerProcess server({"--default-voice", "de"});
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  const auto implicit = phonemes_of(display, speak(control, "zwei"));
  const auto german = phonemes_of(display, speak(control, "zwei", "de"));
  const auto english = phonemes_of(display, speak(control, "zwei", "en"));
  INFO("default: " << implicit << " de: " << german << " en: " << english);
  CHECK(!implicit.empty());
  CHECK(implicit == german);
  CHECK(implicit != english);

  const auto bad = test::run_daemon_briefly("--default-voice xx-nowhere");
  CHECK(bad.status == 2);
  CHECK_THAT(bad.out, Catch::Contains("xx-nowhere"));
}

TEST_CASE("subscribed control clients hear marks as MARK events, at their DAC time") {
  ServerProcess server;
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  answer(control, [](v1::Request& r) { r.mutable_subscribe(); });
  ServerConnection watcher(server.address(), as(v1::ROLE_CONTROL));
  answer(watcher, [](v1::Request& r) { r.mutable_subscribe(); });
  const auto u = speak(control, "<speak>One two <mark name=\"middle\"/> three four.</speak>", {}, true);
  std::optional<v1::UtteranceEvent> started, mark, finished;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!finished && std::chrono::steady_clock::now() < deadline) {
    const auto m = watcher.receive(1s);
    if (!m || !m->has_utterance_event() || m->utterance_event().utterance() != u) continue;
    const auto& e = m->utterance_event();
    if (e.kind() == v1::UtteranceEvent::STARTED) started = e;
    if (e.kind() == v1::UtteranceEvent::MARK) mark = e;
    if (e.kind() == v1::UtteranceEvent::FINISHED) finished = e;
  }
  REQUIRE(started);
  REQUIRE(mark);
  REQUIRE(finished);
  CHECK(mark->mark() == "middle");
  CHECK(mark->position() > 0);
  // Its server time is when the mark's sample is at the DAC: after the start, before the end,
  // where the position says.
  CHECK(mark->server_time_ns() > started->server_time_ns());
  CHECK(mark->server_time_ns() < finished->server_time_ns());
  const double expected = static_cast<double>(started->server_time_ns()) + mark->position() * 1e9 / 22050;
  CHECK(std::abs(static_cast<double>(mark->server_time_ns()) - expected) < 20e6);
}

TEST_CASE("words and marks come in the order of the text, a mark before the word it stands in front of") {
  ServerProcess server;
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  answer(control, [](v1::Request& r) { r.mutable_subscribe()->set_words(true); });
  const auto u = speak(control, "<speak><mark name=\"first\"/>One two <mark name=\"middle\"/>three four.<mark name=\"last\"/></speak>",
                       {}, true);
  std::vector<std::string> order;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  bool finished = false;
  while (!finished && std::chrono::steady_clock::now() < deadline) {
    const auto m = control.receive(1s);
    if (!m || !m->has_utterance_event() || m->utterance_event().utterance() != u) continue;
    const auto& e = m->utterance_event();
    if (e.kind() == v1::UtteranceEvent::WORD) order.push_back(e.word());
    if (e.kind() == v1::UtteranceEvent::MARK) order.push_back("<" + e.mark() + ">");
    finished = e.kind() == v1::UtteranceEvent::FINISHED;
  }
  std::string joined;
  for (const auto& x : order) joined += (joined.empty() ? "" : " ") + x;
  INFO(joined);
  REQUIRE(finished);
  CHECK(joined == "<first> One two <middle> three four <last>");
}
