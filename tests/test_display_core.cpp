// The display's core without a window: the expression layer, the frame composer, the face
// file's look, and the network link with its speech state against a real avspeechd
// (reconnecting after a restart).
// ctest-labels: display
// ctest-link: avspeech_display_core;avspeech_face_render
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <thread>

#include <google/protobuf/util/json_util.h>

#include "avspeech/v1/face.pb.h"
#include "client/core/frame_composer.hpp"
#include "client/core/life/blinks.hpp"
#include "client/display/face_look.hpp"
#include "client/display/server_link.hpp"
#include "client/net/server_connection.hpp"
#include "common/anchor_proto.hpp"
#include "common/proto_json.hpp"
#include "common/data_files.hpp"
#include "common/timeline_proto.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/shipped_look.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
using animation::PoseParam;

using avspeech::test::wait_until;

namespace {

const animation::FaceModel& face() { return test::shipped_face(); }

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
  const auto& tunables = face().tunables();
  CHECK(ExpressionLayer::question_brows(tunables, &t, 400) > 0.5);
  CHECK(ExpressionLayer::question_brows(tunables, &t, 1500) == 0);
  CHECK(ExpressionLayer::question_brows(tunables, nullptr, 400) == 0);
}

namespace {

constexpr std::uint64_t kSeed = 0x5eed;

// Counts the blinks (closing past half) over `seconds`.
int blinks_over(const animation::MotionTunables& tunables, double seconds) {
  int blinks = 0;
  bool in_blink = false;
  for (double t = 0; t < seconds; t += 0.005) {
    const double b = life::rest_blink(tunables, kSeed, t);
    if (b > 0.5 && !in_blink) ++blinks;
    in_blink = b > 0.5;
  }
  return blinks;
}

}  // namespace

TEST_CASE("blink timing and question brows are the face file's") {
  // A face that blinks every second and raises its brows less: the layer follows it.
  animation::FaceModel lively = face();
  lively.tunables().blink_interval = 1.0;
  lively.tunables().blink_jitter = 0.5;
  lively.tunables().question_brow_raise = 0.3;
  CHECK(blinks_over(face().tunables(), 60) < 25);
  CHECK(blinks_over(lively.tunables(), 60) == 60);
  const auto t = question_timeline();
  CHECK(ExpressionLayer::question_brows(lively.tunables(), &t, 350) == Approx(0.3));
  CHECK(ExpressionLayer::question_brows(face().tunables(), &t, 350) == Approx(face().tunables().question_brow_raise));
}

TEST_CASE("blinks at rest come every few seconds, briefly, as a function of time alone") {
  int closed = 0, blinks = 0;
  bool in_blink = false;
  for (double t = 0; t < 60; t += 0.005) {
    const double b = life::rest_blink(face().tunables(), kSeed, t);
    CHECK(b >= 0);
    CHECK(b <= 1);
    if (b > 0.9) ++closed;
    if (b > 0.5 && !in_blink) ++blinks;
    in_blink = b > 0.5;
    CHECK(life::rest_blink(face().tunables(), kSeed, t) == b);  // no state: the same instant, the same answer
  }
  CHECK(blinks >= 10);
  CHECK(blinks <= 30);
  CHECK(closed * 0.005 < 60 * 0.1);  // eyes closed well under a tenth of the time
}

TEST_CASE("a paused or stopped utterance relaxes the mouth instead of freezing it open") {
  auto model = animation::make_motion_model("coarticulation", face());
  const FrameComposer composer(*model);
  SpeechView view;
  view.clock_ready = true;
  view.timeline = std::make_shared<const UtteranceTimeline>(question_timeline());
  view.reading = {1, 200, PlaybackState::playing, from_ns(0)};
  view.server_ns = 200'000'000;
  const Frame speaking = composer.compose(view, 0);
  CHECK(speaking.viseme == Viseme::ih);
  // paused 200 ms in
  view.reading.state = PlaybackState::paused;
  view.reading.since = from_ns(200'000'000);
  view.server_ns = 200'000'000 + 1'000'000'000;  // a second into the pause
  const Frame paused = composer.compose(view, 0);
  const Frame rest = composer.compose_at(nullptr, 0, {}, LifeClock(1.2));  // at the same instant (the life's)
  CHECK(paused.pose.distance(rest.pose) < 1e-9);
  CHECK(speaking.pose.distance(rest.pose) > 0.05);
  CHECK(paused.viseme == Viseme::ih);  // still what was heard when it paused
  // 50 ms into the pause the mouth is on its way to rest
  view.server_ns = 200'000'000 + 50'000'000;
  const Frame relaxing = composer.compose(view, 0);
  CHECK(relaxing.pose.distance(rest.pose) > 1e-3);
  CHECK(relaxing.pose.distance(rest.pose) < speaking.pose.distance(rest.pose));
  // stopped: the same, and nothing is heard any more
  view.reading.state = PlaybackState::stopped;
  view.server_ns = 200'000'000 + 1'000'000'000;
  const Frame stopped = composer.compose(view, 0);
  CHECK(stopped.pose.distance(rest.pose) < 1e-9);
  CHECK(stopped.viseme == Viseme::sil);
  CHECK(stopped.phoneme == nullptr);
}

TEST_CASE("a view's timeline stays as it was while chunks arrive, and is copied only while a view holds it") {
  SpeechState state(face(), {});
  state.connected(0);
  const auto take = [&](const std::string& json) {
    const auto taken = state.receive(json, 1000);
    CHECK(taken.error == "");
  };
  take(R"({"welcome": {"protocolVersion": 1, "sampleRate": 1000}})");
  // The engine's clock request, answered as from a server whose clock is this one.
  std::optional<std::string> out;
  while ((out = state.take_outgoing(1000)))
    if (out->find("clockRequest") != std::string::npos)
      take(R"({"clockReply": {"clientSendNs": "1000", "serverReceiveNs": "1000", "serverSendNs": "1000"}})");
  // 1 kHz from server time 0
  take(R"({"anchor": {"utterance": "7", "rateMillihertz": "1000000", "state": "PLAYBACK_PLAYING", "reason": "ANCHOR_STARTED"}})");
  const auto chunk = [](SampleIndex begin, SampleIndex end) {
    TimelineChunk c;
    c.begin = begin;
    c.end = end;
    c.phonemes = {{"a", begin, end - begin}};
    c.visemes = {{Viseme::aa, begin, end - begin, static_cast<std::uint32_t>(begin / 1000)}};
    v1::Envelope e;
    *e.mutable_timeline() = to_proto(c, 7, 1000);
    return to_json_text(e, false);
  };
  take(chunk(0, 1000));
  const LocalTime at = local_from_ns(500'000'000);  // 0.5 s: sample 500

  SpeechView held = state.view(at);
  REQUIRE(held.timeline);
  CHECK(held.reading.utterance == 7);
  CHECK(held.timeline->covered_end() == 1000);
  take(chunk(1000, 2000));  // arrives while the frame works with `held`
  CHECK(held.timeline->covered_end() == 1000);
  CHECK(held.timeline->phonemes().size() == 1);
  SpeechView later = state.view(at);
  CHECK(later.timeline->covered_end() == 2000);
  CHECK(later.timeline.get() != held.timeline.get());  // the chunk went into a copy

  // Once no view holds it, the next chunk is appended in place: no copy per frame.
  const UtteranceTimeline* address = later.timeline.get();
  held = {};
  later = {};
  take(chunk(2000, 3000));
  const SpeechView now = state.view(at);
  CHECK(now.timeline->covered_end() == 3000);
  CHECK(now.timeline.get() == address);
}

TEST_CASE("the display's link follows the server's speech, and comes back after a restart") {
  const int port = test::free_port();
  const std::string address = "127.0.0.1:" + std::to_string(port);
  auto server = std::make_unique<test::ServerProcess>(std::vector<std::string>{"--listen", address});
  Logger log("test", LogLevel::warning);
  const ServerLink::Options options{address, "", "test display", {100ms, 400ms}};
  SpeechState state(face(), display_engine_config(options, "coarticulation"));
  ServerLink link(options, state, log);
  const auto connected = [&] {
    const SpeechView v = state.view(local_now());
    return v.connection == ConnectionState::connected && v.clock_ready;
  };
  REQUIRE(wait_until(connected, 5s));

  {
    ServerConnection control(address, {});
    v1::Request speak;
    speak.mutable_speak()->set_text(test::kParagraph);
    REQUIRE(control.await_answer(control.send(speak), 5s).has_result());
  }
  double error_ns = 0, bound_ns = 0;
  const auto playing = [&] {
    const SpeechView v = state.view(local_now());
    error_ns = static_cast<double>(v.offset_ns);
    bound_ns = static_cast<double>(v.error_bound_ns);
    return v.reading.state == PlaybackState::playing && v.timeline &&
           v.timeline->phoneme_at(static_cast<SampleIndex>(v.reading.position));
  };
  REQUIRE(wait_until(playing, 5s));
  // Same machine: the true offset is 0, and it must lie within the bound the estimate
  // reports (moments after connecting, on a busy machine, the bound may still be wide).
  CHECK(std::abs(error_ns) <= bound_ns);
  CHECK(test::below("display core: |clock offset| on one machine", std::abs(error_ns) / 1e6, 5.0, "ms"));

  server->terminate();
  REQUIRE(wait_until([&] { return state.view(local_now()).connection != ConnectionState::connected; }, 5s));
  // Disconnected: nothing is heard, the face rests.
  CHECK(state.view(local_now()).reading.state == PlaybackState::stopped);

  server = std::make_unique<test::ServerProcess>(std::vector<std::string>{"--listen", address});
  CHECK(wait_until(connected, 5s));
}

namespace {
// US 5,657,426, FIG. 5 at 22050 Hz: F 58 ms, RR 109 ms, S 147 ms, T 90 ms.
UtteranceTimeline patent_timeline() {
  UtteranceTimeline t(1, 22050);
  TimelineChunk c;
  const std::pair<const char*, Viseme> units[] = {{"f", Viseme::FF}, {"ɹ", Viseme::RR}, {"s", Viseme::SS}, {"t", Viseme::DD}};
  const double durations[] = {58, 109, 147, 90};
  double start = 0;
  for (std::uint32_t i = 0; i < 4; ++i) {
    const SampleIndex a = ms_to_samples(start, 22050), b = ms_to_samples(start + durations[i], 22050);
    c.phonemes.push_back({units[i].first, a, b - a});
    c.visemes.push_back({units[i].second, a, b - a, i});
    start += durations[i];
  }
  c.end = ms_to_samples(start, 22050);
  c.final = true;
  t.append(c);
  return t;
}
}  // namespace

TEST_CASE("the patent's example through the frame path: step shows F then RR; a stalled frame equals an unstalled one") {
  const auto t = patent_timeline();
  const auto at = [&](const FrameComposer& c, double ms) {
    return c.compose_at(&t, ms_to_samples(ms, 22050), {}, 0.5).pose;  // 0.5 s: between blinks
  };
  auto step = animation::make_motion_model("step", face());
  const FrameComposer steps(*step);
  const auto mouth_is = [&](const animation::Pose& p, Viseme v) {
    for (const auto param : {PoseParam::jaw, PoseParam::spread, PoseParam::lower_lip_tuck, PoseParam::protrusion})
      if (std::abs(p[param] - face().viseme_pose(v)[param]) > 1e-9) return false;
    return true;
  };
  CHECK(mouth_is(at(steps, 30), Viseme::FF));
  for (double ms : {62.0, 88.0, 125.0, 147.0}) CHECK(mouth_is(at(steps, ms), Viseme::RR));

  auto cosine = animation::make_motion_model("cosine", face());
  const FrameComposer cosines(*cosine);
  const auto p30 = at(cosines, 30);
  // (The lower lip's tuck is already complete: the f/v rule holds it; the jaw is on its way.)
  const double rest = face().rest()[PoseParam::jaw], f = face().viseme_pose(Viseme::FF)[PoseParam::jaw];
  CHECK(p30[PoseParam::jaw] > std::min(rest, f));
  CHECK(p30[PoseParam::jaw] < std::max(rest, f));

  // Frames at 30 ms then, after a 117 ms stall, at 147 ms; against frames every 16 ms.
  for (const auto name : animation::kMotionModelNames) {
    auto model = animation::make_motion_model(name, face());
    const FrameComposer c(*model);
    (void)at(c, 30);
    const auto stalled = at(c, 147);
    for (double ms = 0; ms < 147; ms += 16) (void)at(c, ms);
    CHECK(stalled == at(c, 147));
  }
}

TEST_CASE("the face file's look: colours and proportions by part name, unknown names refused") {
  const auto& colours = face().look_colours();
  const auto& proportions = face().look_proportions();
  const display::FaceLook& look = test::shipped_look();  // the shipped face names every part
  CHECK(look.eye_y == proportions.at("eye_y"));
  auto colours_with = [&](const std::string& name, const std::string& colour) {
    auto changed = colours;
    changed[name] = colour;
    return changed;
  };
  auto proportions_with = [&](const std::string& name, double value) {
    auto changed = proportions;
    changed[name] = value;
    return changed;
  };
  CHECK(display::look_from(colours_with("iris", "#10203040"), proportions).iris == display::Rgba{16, 32, 48, 64});
  CHECK(display::look_from(colours, proportions_with("eye_y", -0.05)).eye_y == -0.05);
  CHECK_THROWS_WITH(display::look_from(colours_with("irises", "#102030"), proportions),
                    Catch::Contains("unknown colour \"irises\""));
  CHECK_THROWS_WITH(display::look_from(colours_with("iris", "blue"), proportions), Catch::Contains("#rrggbb"));
  CHECK_THROWS_WITH(display::look_from(colours, proportions_with("eye_width", -1)), Catch::Contains("eye_width"));
  CHECK_THROWS_WITH(display::look_from(colours, proportions_with("eyes", 1)), Catch::Contains("unknown proportion"));
}

// The drawing has no defaults for the look: the face file gives every part.
TEST_CASE("a face file leaving out a part of the look is refused with the part named") {
  const auto& colours = face().look_colours();
  const auto& proportions = face().look_proportions();
  // Each part left out in turn (the shipped face loads, so it names every part there is).
  for (const auto& [name, colour] : colours) {
    auto fewer = colours;
    fewer.erase(name);
    CHECK_THROWS_WITH(display::look_from(fewer, proportions), Catch::Equals("face look: missing colour \"" + name + "\""));
  }
  for (const auto& [name, value] : proportions) {
    auto fewer = proportions;
    fewer.erase(name);
    CHECK_THROWS_WITH(display::look_from(colours, fewer), Catch::Equals("face look: missing proportion \"" + name + "\""));
  }
  auto fewer_colours = colours;
  fewer_colours.erase("iris");
  fewer_colours.erase("skin");
  auto fewer_proportions = proportions;
  fewer_proportions.erase("eye_y");
  CHECK_THROWS_WITH(display::look_from(fewer_colours, fewer_proportions),
                    Catch::Equals("face look: missing colours \"skin\", \"iris\"; missing proportion \"eye_y\""));

  // A face file without one, as a display loads it: the face loads, its look does not.
  v1::Face face;
  load_json_message(find_data_file("faces/default.json", AVSPEECH_SOURCE_DATA_DIR), face);
  REQUIRE(face.mutable_look()->mutable_proportions()->erase("eye_y") == 1);
  std::string json;
  REQUIRE(google::protobuf::util::MessageToJsonString(face, &json).ok());
  const auto path = std::filesystem::temp_directory_path() / "avspeech-test-face-without-eye_y.json";
  std::ofstream(path) << json;
  const auto partial = animation::FaceModel::load(path);
  std::filesystem::remove(path);
  CHECK_THROWS_WITH(display::look_of(partial), Catch::Equals("face look: missing proportion \"eye_y\""));
  // (Nor does a look of nothing draw: validate refuses its zero sizes.)
  CHECK_THROWS_AS(display::validate(display::FaceLook{}), std::invalid_argument);
}
