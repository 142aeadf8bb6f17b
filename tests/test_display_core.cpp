// The display's core without a window: the expression layer, the frame composer, and the
// network link with its speech state against a real avspeechd (reconnecting after a restart).
// ctest-labels: display
// ctest-link: avspeech_display_core
#include <catch2/catch.hpp>

#include <thread>

#include "client/display/frame_composer.hpp"
#include "client/display/server_link.hpp"
#include "client/net/server_connection.hpp"
#include "common/data_files.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
using animation::PoseParam;

namespace {

const animation::FaceModel& face() {
  static const animation::FaceModel f = animation::FaceModel::load(find_data_file("faces/default.json"));
  return f;
}

// "Is it? Yes." at 1 kHz: a question sentence, then a statement, with an emotion mark.
UtteranceTimeline question_timeline() {
  UtteranceTimeline t(1, 1000);
  TimelineChunk c;
  c.end = 2000;
  c.final = true;
  c.phonemes = {{"ɪ", 0, 400}, {"z", 400, 300}, {"", 700, 300}, {"j", 1000, 300}, {"ɛ", 1300, 400}, {"s", 1700, 300}};
  for (std::uint32_t i = 0; i < c.phonemes.size(); ++i) {
    const Viseme v[] = {Viseme::ih, Viseme::SS, Viseme::sil, Viseme::ih, Viseme::E, Viseme::SS};
    c.visemes.push_back({v[i], c.phonemes[i].start, c.phonemes[i].duration, i});
  }
  c.sentences = {{0, 0, true}, {7, 1000, false}};
  c.marks = {{"emotion:happy:80", 1000}};
  t.append(c);
  return t;
}

bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return condition();
}

}  // namespace

TEST_CASE("emotion marks follow the documented convention") {
  CHECK(parse_emotion_mark("emotion:happy")->intensity == 1.0);
  CHECK(parse_emotion_mark("emotion:sad:40")->expression == animation::Expression::sad);
  CHECK(parse_emotion_mark("emotion:sad:40")->intensity == Approx(0.4));
  CHECK_FALSE(parse_emotion_mark("emotion:grumpy"));
  CHECK_FALSE(parse_emotion_mark("wave"));
  const auto t = question_timeline();
  const EmotionSetting server{animation::Expression::neutral, 0};
  CHECK(ExpressionLayer::emotion(&t, 500, server).expression == animation::Expression::neutral);
  CHECK(ExpressionLayer::emotion(&t, 1500, server).expression == animation::Expression::happy);
  CHECK(ExpressionLayer::emotion(&t, 1500, server).intensity == Approx(0.8));
}

TEST_CASE("brows rise during a question and not during a statement") {
  const auto t = question_timeline();
  CHECK(ExpressionLayer::question_brows(&t, 400) > 0.5);
  CHECK(ExpressionLayer::question_brows(&t, 1500) == 0);
  CHECK(ExpressionLayer::question_brows(nullptr, 400) == 0);
}

TEST_CASE("blinks come every few seconds, briefly, as a function of time alone") {
  const ExpressionLayer layer;
  int closed = 0, blinks = 0;
  bool in_blink = false;
  for (double t = 0; t < 60; t += 0.005) {
    const double b = layer.blink(t);
    CHECK(b >= 0);
    CHECK(b <= 1);
    if (b > 0.9) ++closed;
    if (b > 0.5 && !in_blink) ++blinks;
    in_blink = b > 0.5;
    CHECK(layer.blink(t) == b);  // no state: the same instant, the same answer
  }
  CHECK(blinks >= 10);
  CHECK(blinks <= 30);
  CHECK(closed * 0.005 < 60 * 0.1);  // eyes closed well under a tenth of the time
}

TEST_CASE("a paused or stopped utterance relaxes the mouth instead of freezing it open") {
  auto model = animation::make_motion_model("coarticulation", face());
  const ExpressionLayer layer;
  const FrameComposer composer(*model, layer);
  auto t = question_timeline();
  SpeechView view;
  view.clock_ready = true;
  view.timeline = &t;
  view.reading = {1, 200, PlaybackState::playing, from_ns(0)};
  view.server_ns = 200'000'000;
  const Frame speaking = composer.compose(view, 0);
  CHECK(speaking.viseme == Viseme::ih);
  view.reading.state = PlaybackState::paused;
  view.server_ns = view.server_ns + 1'000'000'000;  // a second into the pause
  const Frame paused = composer.compose(view, 0);
  const Frame rest = composer.compose_at(nullptr, 0, {}, 0);
  CHECK(paused.pose.distance(rest.pose) < 1e-9);
  CHECK(speaking.pose.distance(rest.pose) > 0.05);
}

TEST_CASE("the display's link follows the server's speech, and comes back after a restart") {
  const int port = test::free_port();
  const std::string address = "127.0.0.1:" + std::to_string(port);
  auto server = std::make_unique<test::ServerProcess>(std::vector<std::string>{"--listen", address});
  Logger log("test", LogLevel::warning);
  SpeechState state;
  ServerLink link({address, "", "test display", 100ms, 400ms}, state, log);
  const auto connected = [&] {
    bool yes = false;
    state.view(to_ns(server_now()), [&](const SpeechView& v) { yes = v.connection == ConnectionState::connected && v.clock_ready; });
    return yes;
  };
  REQUIRE(wait_until(connected, 5s));

  {
    ServerConnection control(address, {});
    v1::Request speak;
    speak.mutable_speak()->set_text(test::kParagraph);
    REQUIRE(control.await_answer(control.send(speak), 5s).has_result());
  }
  double error_ns = 0;
  const auto playing = [&] {
    bool yes = false;
    state.view(to_ns(server_now()), [&](const SpeechView& v) {
      yes = v.reading.state == PlaybackState::playing && v.timeline && v.timeline->phoneme_at(
                                                                             static_cast<SampleIndex>(v.reading.position));
      error_ns = static_cast<double>(v.offset_ns);
    });
    return yes;
  };
  REQUIRE(wait_until(playing, 5s));
  CHECK(std::abs(error_ns) < 500'000);  // same machine: the offset is ~0

  server->terminate();
  REQUIRE(wait_until([&] {
    bool down = false;
    state.view(to_ns(server_now()), [&](const SpeechView& v) { down = v.connection != ConnectionState::connected; });
    return down;
  }, 5s));
  // Disconnected: nothing is heard, the face rests.
  state.view(to_ns(server_now()), [&](const SpeechView& v) { CHECK(v.reading.state == PlaybackState::stopped); });

  server = std::make_unique<test::ServerProcess>(std::vector<std::string>{"--listen", address});
  CHECK(wait_until(connected, 5s));
}
