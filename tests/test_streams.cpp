// Streamed speech over real TCP (issue 13, docs/protocol.md section 8.2): text that arrives
// in fragments, split anywhere, spoken as one utterance; stalls, abandon, interrupt, stop,
// the idle timeout, the limits, SSML marks and JSON lines as typed into nc.
// ctest-labels: server
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <optional>
#include <thread>

#include "client/net/server_connection.hpp"
#include "common/timeline_proto.hpp"
#include "common/utf8.hpp"
#include "tests/support/client_options.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
using test::ServerProcess;

namespace {

ServerConnection::Options as(v1::Role role) { return test::client_options(role, "streams"); }

void subscribe(ServerConnection& control) {
  v1::Request r;
  r.mutable_subscribe()->set_words(true);
  REQUIRE(control.await_answer(control.send(r), 5s).has_result());
}

v1::Envelope open_stream(ServerConnection& control, const std::string& first = {}, bool ssml = false) {
  v1::Request r;
  r.mutable_open_stream()->set_text(first);
  r.mutable_open_stream()->set_ssml(ssml);
  return control.await_answer(control.send(r), 5s);
}

std::uint64_t open_ok(ServerConnection& control, const std::string& first = {}, bool ssml = false) {
  const v1::Envelope answer = open_stream(control, first, ssml);
  REQUIRE(answer.has_result());
  REQUIRE(answer.result().has_stream());
  return answer.result().stream().utterance();
}

// What arrives while a request waits for its answer (events, anchors) goes here.
using OnOther = std::function<void(const v1::Envelope&)>;

v1::Envelope append(ServerConnection& control, std::uint64_t stream, std::string_view bytes, const OnOther& on_other = {}) {
  v1::Request r;
  r.mutable_append_stream()->set_stream(stream);
  r.mutable_append_stream()->set_utf8(std::string(bytes));
  return control.await_answer(control.send(r), 5s, on_other);
}

v1::Envelope close_stream(ServerConnection& control, std::uint64_t stream, const OnOther& on_other = {}) {
  v1::Request r;
  r.mutable_close_stream()->set_stream(stream);
  return control.await_answer(control.send(r), 5s, on_other);
}

v1::Request speak_request(const std::string& text, bool interrupt = false) {
  v1::Request r;
  r.mutable_speak()->set_text(text);
  r.mutable_speak()->set_interrupt(interrupt);
  return r;
}

// The utterance events of one utterance that a subscribed connection receives until its end.
struct Heard {
  int started = 0, finished = 0, cancelled = 0, failed = 0;
  std::vector<std::string> words, marks;
  bool ended() const { return finished + cancelled + failed > 0; }
};

void take_event(const v1::Envelope& m, std::uint64_t utterance, Heard& heard) {
  if (!m.has_utterance_event() || m.utterance_event().utterance() != utterance) return;
  switch (m.utterance_event().kind()) {
    case v1::UtteranceEvent::STARTED: ++heard.started; break;
    case v1::UtteranceEvent::FINISHED: ++heard.finished; break;
    case v1::UtteranceEvent::CANCELLED: ++heard.cancelled; break;
    case v1::UtteranceEvent::FAILED: ++heard.failed; break;
    case v1::UtteranceEvent::WORD: heard.words.push_back(m.utterance_event().word()); break;
    case v1::UtteranceEvent::MARK: heard.marks.push_back(m.utterance_event().mark()); break;
    default: break;
  }
}

// Records the utterance's events that arrive while a request waits for its answer.
OnOther into(Heard& heard, std::uint64_t utterance) {
  return [&heard, utterance](const v1::Envelope& m) { take_event(m, utterance, heard); };
}

// Reads until the utterance has started (at most 5 s).
Heard until_started(ServerConnection& c, std::uint64_t utterance) {
  Heard heard;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (heard.started == 0 && std::chrono::steady_clock::now() < deadline)
    if (auto m = c.receive(50ms)) take_event(*m, utterance, heard);
  return heard;
}

// Reads until the utterance has ended and then a little longer (a second end event would show).
Heard listen(ServerConnection& c, std::uint64_t utterance, Heard heard = {}, std::chrono::milliseconds limit = 30s) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  std::optional<std::chrono::steady_clock::time_point> linger;
  while (std::chrono::steady_clock::now() < (linger ? *linger : deadline)) {
    auto m = c.receive(50ms);
    if (m) take_event(*m, utterance, heard);
    if (heard.ended() && !linger) linger = std::chrono::steady_clock::now() + 300ms;
  }
  return heard;
}

// Everything a display receives about one utterance, assembled as the client core does.
UtteranceTimeline timeline_seen(ServerConnection& display, std::uint64_t utterance, std::chrono::milliseconds limit) {
  UtteranceTimeline timeline(utterance, 22050);
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!timeline.finished() && std::chrono::steady_clock::now() < deadline) {
    auto m = display.receive(100ms);
    if (m && m->has_timeline() && m->timeline().utterance() == utterance) timeline.append(from_proto(m->timeline()));
  }
  return timeline;
}

// The text's code points [begin, begin + length).
std::string code_points(const std::string& text, std::uint32_t begin, std::uint32_t length) {
  return std::string(utf8::CodePointIndex(text).substr(begin, length));
}

}  // namespace

TEST_CASE("a stream split at every byte of a multi-byte text is one utterance with the whole text's words") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  subscribe(control);
  const std::string text = "Gr\u00FC\u00DFe aus M\u00FCnchen, sagte sie. \u00C7a va tr\u00E8s bien? Danke sch\u00F6n.";
  const std::uint64_t stream = open_ok(control);
  Heard heard;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const v1::Envelope answer = append(control, stream, text.substr(i, 1), into(heard, stream));
    REQUIRE(answer.has_result());
    CHECK(answer.result().appended().received_bytes() == i + 1);
  }
  const v1::Envelope closed = close_stream(control, stream, into(heard, stream));
  REQUIRE(closed.has_result());
  CHECK(closed.result().appended().closed());
  heard = listen(control, stream, heard);
  CHECK(heard.started == 1);
  CHECK(heard.finished == 1);
  CHECK(heard.cancelled + heard.failed == 0);

  const UtteranceTimeline timeline = timeline_seen(display, stream, 10s);
  REQUIRE(timeline.finished());
  REQUIRE(timeline.words().size() >= 9);
  for (const auto& w : timeline.words()) CHECK(code_points(text, w.text_begin, w.text_length) == w.text);
  CHECK(timeline.words().front().text == "Gr\u00FC\u00DFe");
  CHECK(timeline.words().back().text == "sch\u00F6n");
  REQUIRE(timeline.sentences().size() >= 3);
  CHECK(std::count_if(timeline.sentences().begin(), timeline.sentences().end(),
                      [](const SentenceStart& s) { return s.question; }) == 1);
}

TEST_CASE("speech starts before the stream closes, waits through a stall, and goes on") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  subscribe(control);
  const std::uint64_t stream = open_ok(control, "The first sentence is here. And the sec");
  Heard heard = until_started(control, stream);
  REQUIRE(heard.started == 1);  // heard while the stream is open and its second sentence unfinished

  // The first sentence lasts under two seconds; then the speech waits for text, the stream
  // open, the anchors saying the position stands still.
  bool stalled = false;
  const auto stall_until = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < stall_until) {
    if (auto m = display.receive(50ms)) {
      if (m->has_anchor() && m->anchor().utterance() == stream && m->anchor().reason() == v1::ANCHOR_UNDERRUN)
        stalled = true;
      if (m->has_utterance_event()) take_event(*m, stream, heard);
    }
    if (auto m = control.receive(1ms)) take_event(*m, stream, heard);
  }
  CHECK(stalled);
  CHECK_FALSE(heard.ended());
  REQUIRE(append(control, stream, "ond one follows.", into(heard, stream)).has_result());
  REQUIRE(close_stream(control, stream, into(heard, stream)).has_result());
  heard = listen(control, stream, heard);
  CHECK(heard.started == 1);
  CHECK(heard.finished == 1);
  std::string words;
  for (const auto& w : heard.words) words += w + "|";
  INFO(words);
  CHECK(std::find(heard.words.begin(), heard.words.end(), "second") != heard.words.end());
  CHECK(std::find(heard.words.begin(), heard.words.end(), "follows") != heard.words.end());
}

namespace {

// Each stall of an utterance: from an underrun anchor to its next anchor that is not periodic.
std::vector<double> stalls_ms(const std::vector<v1::AudioAnchor>& anchors, std::uint64_t utterance) {
  std::vector<double> out;
  for (std::size_t i = 0; i < anchors.size(); ++i) {
    if (anchors[i].utterance() != utterance || anchors[i].reason() != v1::ANCHOR_UNDERRUN) continue;
    for (std::size_t j = i + 1; j < anchors.size(); ++j) {
      if (anchors[j].utterance() != utterance || anchors[j].reason() == v1::ANCHOR_PERIODIC) continue;
      out.push_back(static_cast<double>(anchors[j].server_time_ns() - anchors[i].server_time_ns()) / 1e6);
      break;
    }
  }
  return out;
}

// A text streamed one word at a time, `slowdown` times slower than the server speaks it in
// one Speak (its anchors measure that first), as a display sees it: the anchors and the
// stream's timeline.
struct FedStream {
  std::uint64_t utterance = 0;
  std::chrono::nanoseconds word_interval{};
  std::vector<v1::AudioAnchor> anchors;
  UtteranceTimeline timeline{0, 22050};
  int finished = 0;
};

FedStream feed_words(const std::string& text, double slowdown) {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  subscribe(control);
  std::mutex seen_mutex;
  std::vector<v1::AudioAnchor> anchors;
  std::vector<v1::Envelope> timelines;
  std::atomic<bool> listening{true};
  std::thread reader([&] {
    while (listening)
      if (auto m = display.receive(50ms); m && (m->has_anchor() || m->has_timeline())) {
        std::lock_guard lock(seen_mutex);
        if (m->has_anchor())
          anchors.push_back(m->anchor());
        else
          timelines.push_back(*m);
      }
  });
  const auto anchors_now = [&] {
    std::lock_guard lock(seen_mutex);
    return anchors;
  };
  std::vector<std::string> words;
  for (std::size_t begin = 0; begin < text.size();) {
    const std::size_t end = std::min(text.find(' ', begin + 1), text.size());
    words.push_back(text.substr(begin, end - begin));  // a word with the space before it
    begin = end;
  }

  const v1::Envelope spoken = control.await_answer(control.send(speak_request(text)), 5s);
  REQUIRE(spoken.has_result());
  const std::uint64_t speech = spoken.result().speak().utterance();
  std::optional<std::int64_t> started_ns, ended_ns;
  for (const auto deadline = std::chrono::steady_clock::now() + 30s;
       !ended_ns && std::chrono::steady_clock::now() < deadline;) {
    (void)control.receive(50ms);
    for (const auto& a : anchors_now()) {
      if (a.utterance() != speech) continue;
      if (a.reason() == v1::ANCHOR_STARTED) started_ns = a.server_time_ns();
      if (a.reason() == v1::ANCHOR_ENDED) ended_ns = a.server_time_ns();
    }
  }
  REQUIRE(started_ns);
  REQUIRE(ended_ns);
  FedStream fed;
  fed.word_interval = std::chrono::nanoseconds(
      static_cast<std::int64_t>(static_cast<double>(*ended_ns - *started_ns) * slowdown / static_cast<double>(words.size())));
  INFO("one Speak: " << (*ended_ns - *started_ns) / 1000000 << " ms; fed a word every "
                     << fed.word_interval.count() / 1000000 << " ms");

  fed.utterance = open_ok(control);
  Heard heard;
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < words.size(); ++i) {
    std::this_thread::sleep_until(start + fed.word_interval * static_cast<std::int64_t>(i));
    REQUIRE(append(control, fed.utterance, words[i], into(heard, fed.utterance)).has_result());
  }
  REQUIRE(close_stream(control, fed.utterance, into(heard, fed.utterance)).has_result());
  heard = listen(control, fed.utterance, heard);
  listening = false;
  reader.join();
  fed.finished = heard.finished;
  fed.anchors = anchors;
  fed.timeline = UtteranceTimeline(fed.utterance, 22050);
  for (const v1::Envelope& m : timelines)
    if (m.timeline().utterance() == fed.utterance) fed.timeline.append(from_proto(m.timeline()));
  return fed;
}

std::string listed(const std::vector<double>& stalls) {
  std::string seen;
  for (double ms : stalls) seen += std::to_string(static_cast<int>(ms)) + " ms ";
  return seen;
}

}  // namespace

TEST_CASE("text arriving at the speed of speech is spoken without long stalls") {
  // Issue 20: text at about the rate of speech (one word every 0.35 s) stalled the sound
  // for 1.35 s, 0.08 s and 0.99 s in a 10-second stream: the speech caught up with the
  // text, then waited for the time rules. The start rule holds the speech until what is
  // buffered lasts at the rates seen. Here the words come exactly at the speed at which the
  // server speaks the same text in one Speak (a word every 310 ms here). Before the rule
  // the stream stalled 0.73 s after "Sure," and 1.36 s after the first sentence; with it,
  // not at all (first sound 2.2 s after the first word).
  const FedStream fed = feed_words(
      "Sure, here is a short overview. The museum opens at nine in the morning and closes at six in the evening, "
      "except on Mondays, when it stays closed. Children under twelve get in for free, and the guided tours "
      "leave every hour from the main hall.",
      1.0);
  REQUIRE(fed.finished == 1);
  const std::vector<double> stalls = stalls_ms(fed.anchors, fed.utterance);
  INFO("stalls: " << listed(stalls));
  // A margin far above a busy machine's delays (the feed's steps slip a little) and far
  // below the stalls the old policy made here.
  CHECK(std::none_of(stalls.begin(), stalls.end(), [](double ms) { return ms >= 600; }));
}

TEST_CASE("text slower than speech waits only at phrase boundaries, never between two words of a phrase") {
  // Issue 20: text slower than speech cannot be spoken without silence, but a listener hears
  // a wait between two words of a phrase as a hesitation, a longer pause at a comma or a
  // full stop not. Fed at half the speed the server speaks it, the stream is spoken in whole
  // phrases: each wait falls where punctuation stands. (Under the start rule alone, the
  // speech ran out inside phrases.)
  const std::string text =
      "Sure, here is a short overview. The museum opens at nine in the morning, and it closes at six "
      "in the evening. Tickets cost twelve euros.";
  const FedStream fed = feed_words(text, 2.0);
  REQUIRE(fed.finished == 1);
  const auto& words = fed.timeline.words();
  REQUIRE(words.size() >= 20);
  std::vector<double> inside, at_boundaries;
  std::vector<std::string> where;
  for (std::size_t i = 0; i < fed.anchors.size(); ++i) {
    const v1::AudioAnchor& a = fed.anchors[i];
    if (a.utterance() != fed.utterance || a.reason() != v1::ANCHOR_UNDERRUN) continue;
    const std::vector<v1::AudioAnchor> from_here(fed.anchors.begin() + static_cast<std::ptrdiff_t>(i), fed.anchors.end());
    const std::vector<double> lasted = stalls_ms(from_here, fed.utterance);
    if (lasted.empty()) continue;
    // The silence falls between the last word begun before the position and the next one.
    const auto next = std::find_if(words.begin(), words.end(), [&](const WordSegment& w) { return w.start >= a.position(); });
    if (next == words.begin() || next == words.end()) continue;  // before the first word or after the last
    const WordSegment& before = *(next - 1);
    const std::string between =
        code_points(text, before.text_begin + before.text_length, next->text_begin - before.text_begin - before.text_length);
    const bool boundary = between.find_first_of(".,;:!?") != std::string::npos;
    (boundary ? at_boundaries : inside).push_back(lasted.front());
    where.push_back(before.text + "|" + next->text + " " + std::to_string(static_cast<int>(lasted.front())) + " ms");
  }
  std::string seen;
  for (const auto& w : where) seen += w + "; ";
  INFO("waits (word before|word after): " << seen);
  // The text comes slower than speech: it cannot go without waits, and they are heard.
  CHECK(!at_boundaries.empty());
  // 100 ms: above what a busy machine's scheduling makes of a piece's synthesis, far below
  // the waits inside phrases that the start rule alone made here.
  CHECK(std::none_of(inside.begin(), inside.end(), [](double ms) { return ms >= 100; }));
}

TEST_CASE("a stream whose connection goes is spoken up to what arrived, then ends; so is an idle one") {
  ServerProcess server({"--stream-idle-ms", "400"});
  ServerConnection listener(server.address(), as(v1::ROLE_CONTROL));
  subscribe(listener);
  std::uint64_t abandoned = 0;
  {
    ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
    abandoned = open_ok(control, "This was sent before the client left, and");
  }
  Heard heard = listen(listener, abandoned);
  CHECK(heard.started == 1);
  CHECK(heard.finished == 1);
  CHECK(std::find(heard.words.begin(), heard.words.end(), "left") != heard.words.end());
  CHECK(server.log().find("ended without closing it") != std::string::npos);

  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  const std::uint64_t idle = open_ok(control, "Nobody closes this stream");
  heard = listen(listener, idle);
  CHECK(heard.finished == 1);
  CHECK(std::find(heard.words.begin(), heard.words.end(), "stream") != heard.words.end());
  CHECK(server.log().find("no text for 400 ms") != std::string::npos);
  const v1::Envelope late = append(control, idle, "more");
  REQUIRE(late.has_error());
  CHECK(late.error().code() == v1::ERROR_INVALID_ARGUMENT);
}

TEST_CASE("an interrupting Speak and Stop end a stream; later fragments are refused") {
  ServerProcess server;
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  subscribe(control);
  const std::uint64_t stream = open_ok(control, "A stream that is interrupted while it speaks. It goes on and on.");
  Heard heard = until_started(control, stream);
  REQUIRE(heard.started == 1);
  const v1::Envelope spoken = control.await_answer(control.send(speak_request("Now me.", true)), 5s, into(heard, stream));
  REQUIRE(spoken.has_result());
  heard = listen(control, stream, heard, 5s);
  CHECK(heard.cancelled == 1);
  CHECK(heard.finished == 0);
  const v1::Envelope late = append(control, stream, " More.");
  REQUIRE(late.has_error());
  CHECK(late.error().code() == v1::ERROR_INVALID_ARGUMENT);

  const std::uint64_t second = open_ok(control, "Stopped before long. This is not heard.");
  v1::Request stop;
  stop.mutable_stop();
  REQUIRE(control.await_answer(control.send(stop), 5s).has_result());
  heard = listen(control, second, {}, 5s);
  CHECK(heard.cancelled == 1);
  CHECK(append(control, second, "x").has_error());
}

TEST_CASE("stream limits: fragment size, unspoken text, streams per connection, bad text, another's stream") {
  ServerProcess server({"--stream-buffer-kb", "1", "--stream-fragment-kb", "1", "--max-streams-per-client", "2"});
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  ServerConnection other(server.address(), as(v1::ROLE_CONTROL));
  // A long utterance first: the streams wait behind it, so their text stays unspoken.
  REQUIRE(control.await_answer(control.send(speak_request(std::string(40, 'a') + " long utterance first.")), 5s)
              .has_result());
  const std::uint64_t stream = open_ok(control);

  const v1::Envelope huge = append(control, stream, std::string(1025, 'x'));
  REQUIRE(huge.has_error());
  CHECK(huge.error().code() == v1::ERROR_TOO_LARGE);
  REQUIRE(append(control, stream, std::string(600, 'y')).has_result());
  const v1::Envelope full = append(control, stream, std::string(600, 'z'));
  REQUIRE(full.has_error());
  CHECK(full.error().code() == v1::ERROR_QUEUE_FULL);
  CHECK(full.error().message().find("again") != std::string::npos);

  const v1::Envelope bad = append(control, stream, "\xC3\x28");
  REQUIRE(bad.has_error());
  CHECK(bad.error().code() == v1::ERROR_INVALID_ARGUMENT);
  const v1::Envelope theirs = append(other, stream, "mine now");
  REQUIRE(theirs.has_error());
  CHECK(theirs.error().message().find("another connection") != std::string::npos);

  open_ok(control);
  const v1::Envelope third = open_stream(control);
  REQUIRE(third.has_error());
  CHECK(third.error().code() == v1::ERROR_QUEUE_FULL);
  // Nothing of that touched anyone else.
  const v1::Envelope status = [&] {
    v1::Request r;
    r.mutable_get_status();
    return other.await_answer(other.send(r), 5s);
  }();
  CHECK(status.has_result());
  CHECK(open_ok(other) > 0);
}

TEST_CASE("SSML marks inside a stream are honoured, split across fragments") {
  ServerProcess server;
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  subscribe(control);
  const std::string ssml =
      "<speak>Hello <mark name=\"first\"/> there. Next <prosody rate=\"slow\">slowly, <mark name=\"second\"/> "
      "said.</prosody> End.</speak>";
  const std::uint64_t stream = open_ok(control, {}, true);
  Heard heard;
  for (std::size_t i = 0; i < ssml.size(); i += 7)
    REQUIRE(append(control, stream, ssml.substr(i, 7), into(heard, stream)).has_result());
  REQUIRE(close_stream(control, stream, into(heard, stream)).has_result());
  heard = listen(control, stream, heard);
  CHECK(heard.finished == 1);
  CHECK(heard.marks == std::vector<std::string>{"first", "second"});
}

TEST_CASE("JSON lines typed into nc stream speech") {
  ServerProcess server;
  // What docs/protocol.md shows: stream 0 is this connection's newest open stream.
  const std::string lines =
      "{\"hello\":{\"protocolVersion\":1,\"role\":\"ROLE_CONTROL\",\"clientName\":\"nc\"}}\\n"
      "{\"request\":{\"id\":1,\"subscribe\":{}}}\\n"
      "{\"request\":{\"id\":2,\"openStream\":{}}}\\n"
      "{\"request\":{\"id\":3,\"appendStream\":{\"text\":\"Hello from a \"}}}\\n"
      "{\"request\":{\"id\":4,\"appendStream\":{\"text\":\"shell. How are\"}}}\\n"
      "{\"request\":{\"id\":5,\"closeStream\":{\"text\":\" you?\"}}}\\n";
  const auto result = test::run_command("(printf '" + lines + "'; sleep 6) | timeout 10 nc -N 127.0.0.1 " +
                                        std::to_string(server.port()) + " 2>&1");
  INFO(result.out);
  CHECK(result.out.find("\"appended\"") != std::string::npos);
  CHECK(result.out.find("\"STARTED\"") != std::string::npos);
  CHECK(result.out.find("\"FINISHED\"") != std::string::npos);
  CHECK(result.out.find("\"error\"") == std::string::npos);
}
