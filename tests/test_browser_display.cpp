// The display engine's C interface (client/engine/avspeech_engine.h), natively: the same
// sources the browser runs as WebAssembly and Python loads as libavspeech_engine.so. The face
// reaches it as text without losing a bit; fed the protocol's JSON messages, it shows what the
// client core shows for the same messages, pose for pose, and captions the words as the
// native overlay does, spaces and all; it paints the native renderer's pixels, byte for
// byte. Bad input through the C interface is an error it reports, never a crash.
// ctest-labels: unit;display;web
// ctest-link: avspeech_engine;avspeech_face_render
// ctest-env: ASAN_OPTIONS=detect_leaks=0:halt_on_error=1
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "client/core/frame_composer.hpp"
#include "client/core/overlay_text.hpp"
#include "client/display/face_renderer.hpp"
#include "client/engine/avspeech_engine.h"
#include "common/animation/face_text.hpp"
#include "tests/support/shipped_look.hpp"

using namespace avspeech;
using Json = nlohmann::json;
using test::shipped_face;
using test::shipped_look;

namespace {

// Three phonemes of 100 ms at 22050 Hz from sample 0: m (PP), a (aa), pause.
TimelineChunk three_phonemes() {
  TimelineChunk c;
  c.begin = 0;
  c.end = 6615;
  c.final = true;
  c.phonemes = {{"m", 0, 2205, 0}, {"a", 2205, 2205, 0}, {"", 4410, 2205, 0}};
  c.visemes = {{Viseme::PP, 0, 2205, 0}, {Viseme::aa, 2205, 2205, 1}, {Viseme::sil, 4410, 2205, 2}};
  return c;
}

std::string config(const std::string& motion = "coarticulation") {
  return Json{{"face", animation::face_text(shipped_face())}, {"motion", motion}}.dump();
}

int receive(avs_engine* e, const Json& message, std::int64_t at) {
  const std::string text = message.dump();
  return avs_engine_receive(e, text.data(), text.size(), at);
}

std::vector<std::string> outgoing(avs_engine* e, std::int64_t now) {
  std::vector<std::string> out;
  char buffer[4096];
  for (std::size_t n; (n = avs_engine_take_outgoing(e, now, buffer, sizeof buffer)) > 0;) out.emplace_back(buffer, n);
  return out;
}

// A welcome, then the engine's clock requests answered by a server whose clock is `offset`
// ahead of this one, 300 ns after each was sent; the samples the native model gets the same.
void welcome_and_clock(avs_engine* e, DisplayModel& native, std::int64_t offset) {
  avs_engine_connected(e, 0);
  native.on_connected();
  REQUIRE(receive(e, {{"welcome", {{"protocolVersion", 1}, {"sampleRate", 22050}}}}, 1) == 0);
  for (int i = 0; i < 8; ++i) {
    const std::int64_t t1 = 1'000'000'000 + i * 1'000'000;
    for (const std::string& m : outgoing(e, t1)) {
      const Json sent = Json::parse(m);
      if (!sent.contains("clockRequest")) continue;
      const std::int64_t echoed = std::stoll(sent["clockRequest"]["clientSendNs"].get<std::string>());
      REQUIRE(receive(e, {{"clockReply", {{"clientSendNs", std::to_string(echoed)},
                                           {"serverReceiveNs", std::to_string(echoed + offset + 100)},
                                           {"serverSendNs", std::to_string(echoed + offset + 200)}}}},
                      echoed + 300) == 0);
      native.add_clock_sample({echoed, echoed + offset + 100, echoed + offset + 200, echoed + 300});
    }
    avs_engine_next_wake_ns(e);
  }
}

Json chunk_json(const TimelineChunk& c, UtteranceId utterance, int rate) {
  Json phonemes = Json::array(), visemes = Json::array(), words = Json::array(), sentences = Json::array();
  for (const auto& p : c.phonemes)
    phonemes.push_back({{"ipa", p.ipa}, {"start", std::to_string(p.start)}, {"duration", std::to_string(p.duration)},
                        {"closure", std::to_string(p.closure)}});
  for (const auto& v : c.visemes)
    visemes.push_back({{"viseme", std::string(viseme_name(v.viseme))}, {"start", std::to_string(v.start)},
                       {"duration", std::to_string(v.duration)}, {"phoneme", v.phoneme}});
  for (const auto& w : c.words)
    words.push_back({{"text", w.text}, {"textBegin", w.text_begin}, {"textLength", w.text_length},
                     {"start", std::to_string(w.start)}, {"duration", std::to_string(w.duration)}});
  for (const auto& s : c.sentences)
    sentences.push_back({{"textBegin", s.text_begin}, {"start", std::to_string(s.start)}, {"question", s.question}});
  return {{"timeline",
           {{"utterance", std::to_string(utterance)}, {"sampleRate", rate}, {"begin", std::to_string(c.begin)},
            {"end", std::to_string(c.end)}, {"final", c.final}, {"phonemes", phonemes}, {"visemes", visemes},
            {"words", words}, {"sentences", sentences}}}};
}

}  // namespace

TEST_CASE("the face as text reads back as the same face, to the last bit") {
  const auto& face = shipped_face();
  const std::string text = animation::face_text(face);
  const animation::FaceModel again(animation::face_parts_from_text(text), "text");
  CHECK(animation::face_text(again) == text);
  for (const Viseme v : all_visemes())
    for (const auto p : animation::all_params()) CHECK(again.viseme_pose(v)[p] == face.viseme_pose(v)[p]);
  CHECK(again.tunables().lip_spring_omega == face.tunables().lip_spring_omega);
  CHECK(again.look_colours() == face.look_colours());
  CHECK(again.look_proportions() == face.look_proportions());

  // A photo face: its landmarks, pose and turn share too; its picture by its file's name.
  const auto photo = animation::FaceModel::load(animation::FaceModel::find("photo", AVSPEECH_SOURCE_DATA_DIR), AVSPEECH_SOURCE_DATA_DIR);
  REQUIRE(photo.photo());
  const std::string photo_text = animation::face_text(photo);
  const animation::FaceModel photo_again(animation::face_parts_from_text(photo_text), "text");
  CHECK(animation::face_text(photo_again) == photo_text);
  REQUIRE(photo_again.photo());
  CHECK(photo_again.photo()->landmarks == photo.photo()->landmarks);
  CHECK(photo_again.photo()->head_turn_share == photo.photo()->head_turn_share);
  CHECK(photo_again.photo()->image == "astronaut-face.png");
}

TEST_CASE("a face text with an unknown key or a bad number is refused with its line") {
  const std::string good = animation::face_text(shipped_face());
  CHECK_THROWS_WITH(animation::face_parts_from_text(good + "viseme.XX.jaw 0.5\n"), Catch::Contains("unknown viseme"));
  CHECK_THROWS_WITH(animation::face_parts_from_text(good + "motion.nonsense 1\n"), Catch::Contains("unknown motion"));
  CHECK_THROWS_WITH(animation::face_parts_from_text("viseme.aa.jaw half\n"), Catch::Contains("line 1"));
  CHECK_THROWS_WITH(animation::face_parts_from_text("colour.skin.x #fff\n"), Catch::Contains("unknown key"));
  // A value out of range is the face model's to refuse, as for a face file.
  std::string out_of_range = good + "viseme.aa.jaw 7\n";
  CHECK_THROWS(animation::FaceModel(animation::face_parts_from_text(out_of_range), "text"));
}

TEST_CASE("fed the protocol's JSON, the engine shows what the client core shows, and says what it sends") {
  avs_engine* e = avs_engine_create(config().c_str());
  REQUIRE(std::string(avs_engine_error(e)) == "");

  // The client core, fed the same messages.
  DisplayModel native;
  const auto motion = animation::make_motion_model("coarticulation", shipped_face());
  const FrameComposer composer(*motion);

  // The hello first, then the first clock exchange's warm-up; the real request waits for
  // the warm-up's reply.
  avs_engine_connected(e, 5);
  const auto first = outgoing(e, 7);
  REQUIRE(first.size() == 2);
  CHECK(Json::parse(first[0])["hello"]["role"] == "ROLE_DISPLAY");
  CHECK(Json::parse(first[1])["clockRequest"]["clientSendNs"] == "7");
  CHECK(avs_engine_next_wake_ns(e) > 7);  // nothing due until the reply
  REQUIRE(receive(e, {{"clockReply", {{"clientSendNs", "7"}, {"serverReceiveNs", "100"}, {"serverSendNs", "200"}}}}, 9) == 0);
  const auto real = outgoing(e, 10);
  REQUIRE(real.size() == 1);
  CHECK(Json::parse(real[0])["clockRequest"]["clientSendNs"] == "10");

  // Server clock = local + 5 s; an anchor starting utterance 3 at server 10 s.
  welcome_and_clock(e, native, 5'000'000'000);
  REQUIRE(receive(e, {{"anchor", {{"serverTimeNs", "10000000000"}, {"utterance", "3"}, {"rateMillihertz", "22050000"},
                                  {"state", "PLAYBACK_PLAYING"}, {"reason", "ANCHOR_STARTED"}}}},
                  2'000'000'000) == 0);
  native.add_anchor({from_ns(10'000'000'000), 3, 0, 22'050'000, PlaybackState::playing, AudioAnchor::Reason::started});
  const TimelineChunk chunk = three_phonemes();
  REQUIRE(receive(e, chunk_json(chunk, 3, 22050), 2'000'000'000) == 0);
  CHECK(std::string(avs_engine_last_chunk_outcome(e)) == "started");
  CHECK(native.add_timeline(3, 22050, chunk) == ChunkOutcome::started);

  // Frames across the utterance: local 5.0 s is server 10.0 s, the utterance's start.
  const Json names = Json::parse(avs_engine_pose_names(e));
  for (std::int64_t local_ms = 4990; local_ms < 5320; local_ms += 17) {
    const std::int64_t local_ns = local_ms * 1'000'000;
    const Json view = Json::parse(avs_engine_view_json(e, local_ns));
    const Frame frame = composer.compose(native.view(local_from_ns(local_ns)), static_cast<double>(local_ns) * 1e-9);
    for (const auto p : animation::all_params())
      CHECK(view["pose"][std::string(animation::param_name(p))].get<double>() == frame.pose[p]);
    CHECK(view["viseme"] == std::string(viseme_name(frame.viseme)));
    CHECK(view["clock"]["ready"] == true);
    const std::string line = avs_engine_frame_log_line(e, local_ns);
    CHECK_THAT(line, Catch::Contains("\"position\":" + std::to_string(frame.position) + ","));
  }
  CHECK(names.size() == animation::kPoseParamCount);
  avs_engine_destroy(e);
}

TEST_CASE("the engine's caption is the native overlay's: the words heard around the highlighted one, spaces kept") {
  // "The shop closes in ten minutes." with "in" heard, inside the sentence.
  TimelineChunk c;
  c.end = 6000;
  c.final = true;
  const char* words[] = {"The", "shop", "closes", "in", "ten", "minutes."};
  for (std::uint32_t i = 0; i < 6; ++i) {
    c.phonemes.push_back({"a", i * 1000, 1000, 0});
    c.visemes.push_back({Viseme::aa, i * 1000, 1000, i});
    c.words.push_back({words[i], i * 7, 3, i * 1000, 1000});
  }
  c.sentences = {{0, 0, false}};
  avs_engine* e = avs_engine_create(config().c_str());
  avs_engine_connected(e, 0);
  REQUIRE(receive(e, {{"welcome", {{"sampleRate", 1000}}}}, 0) == 0);
  REQUIRE(receive(e, chunk_json(c, 1, 1000), 0) == 0);
  REQUIRE(receive(e, {{"anchor", {{"utterance", "1"}, {"position", "3500"}, {"state", "PLAYBACK_PAUSED"}}}}, 0) == 0);
  const Json view = Json::parse(avs_engine_view_at_server_json(e, 0));
  const Json caption = view["overlay"]["caption"];
  REQUIRE(caption.size() == 3);
  CHECK(caption[0] == Json{{"text", "The shop closes "}, {"highlighted", false}});
  CHECK(caption[1] == Json{{"text", "in"}, {"highlighted", true}});
  CHECK(caption[2] == Json{{"text", " ten minutes."}, {"highlighted", false}});
  // The native display draws the runs of overlay_text for the same frame: the same ones.
  UtteranceTimeline timeline(1, 1000);
  timeline.append(c);
  Frame frame;
  frame.timeline = &timeline;
  frame.position = 3500;
  frame.state = PlaybackState::paused;
  frame.word = timeline.word_at(3500);
  const auto native = display::overlay_text(frame, SpeechView{}, 0).caption;
  REQUIRE(native.size() == caption.size());
  for (std::size_t i = 0; i < native.size(); ++i) {
    CHECK(native[i].text == caption[i]["text"]);
    CHECK(native[i].highlighted == caption[i]["highlighted"]);
  }
  avs_engine_destroy(e);
}

TEST_CASE("the engine paints the native renderer's pixels") {
  avs_engine* h = avs_engine_create(config().c_str());
  REQUIRE(std::string(avs_engine_error(h)) == "");
  display::OffscreenFace native(320, 240, shipped_look());
  for (const Viseme v : {Viseme::sil, Viseme::PP, Viseme::aa, Viseme::ou, Viseme::FF}) {
    const animation::Pose& pose = shipped_face().viseme_pose(v);
    double values[animation::kPoseParamCount];
    for (const auto p : animation::all_params()) values[static_cast<std::size_t>(p)] = pose[p];
    const std::uint8_t* pixels = avs_engine_paint_pose(h, values, animation::kPoseParamCount, 320, 240);
    REQUIRE(pixels != nullptr);
    native.render(pose);
    std::size_t differing = 0;
    for (int y = 0; y < 240; ++y)
      differing += std::memcmp(pixels + y * 320 * 4, native.pixels().data() + y * native.pitch(), 320 * 4) != 0;
    INFO("viseme " << viseme_name(v));
    CHECK(differing == 0);
  }
  avs_engine_destroy(h);
}

TEST_CASE("painted over its last frame, the face is the whole paint's, byte for byte") {
  // Frames that move every part (jaw, lips, blinks, brows) one after another, at two sizes,
  // as the browser display paints them (paint_over_last into one image) and painted whole.
  const display::FaceLook& look = shipped_look();
  display::FacePainter over_last(look), whole(look);
  std::vector<animation::Pose> poses;
  for (const Viseme v : {Viseme::sil, Viseme::aa, Viseme::PP, Viseme::ou, Viseme::FF, Viseme::E, Viseme::TH, Viseme::sil})
    poses.push_back(shipped_face().viseme_pose(v));
  for (int i = 0; i < 6; ++i) {
    animation::Pose p = poses[static_cast<std::size_t>(i)];
    p[animation::PoseParam::blink] = i % 3 == 0 ? 1.0 : 0.4 * i;
    p[animation::PoseParam::brow_raise] = i % 2 ? -1.0 : 1.0;
    p[animation::PoseParam::brow_furrow] = 0.2 * i;
    p[animation::PoseParam::mouth_corners] = i % 2 ? 1.0 : -1.0;
    poses.push_back(p);
  }
  poses.push_back({});
  for (auto [w, h] : {std::pair{640, 480}, std::pair{1920, 1080}, std::pair{640, 480}}) {
    std::vector<std::uint8_t> image(static_cast<std::size_t>(w) * h * 4), expected(image.size());
    for (std::size_t k = 0; k < poses.size(); ++k) {
      over_last.paint_over_last({image.data(), w * 4, w, h}, poses[k]);
      whole.paint({expected.data(), w * 4, w, h}, poses[k]);
      INFO(w << "x" << h << " frame " << k);
      CHECK(image == expected);
    }
  }
  // Another canvas in between, or a change of look, is painted whole.
  std::vector<std::uint8_t> image(320 * 240 * 4), other(image.size()), expected(image.size());
  over_last.paint_over_last({image.data(), 320 * 4, 320, 240}, poses[1]);
  over_last.paint_over_last({other.data(), 320 * 4, 320, 240}, poses[2]);
  std::fill(image.begin(), image.end(), std::uint8_t{0});
  over_last.paint_over_last({image.data(), 320 * 4, 320, 240}, poses[3]);
  whole.paint({expected.data(), 320 * 4, 320, 240}, poses[3]);
  CHECK(image == expected);
}

TEST_CASE("bad input through the C interface is reported, never a crash") {
  avs_engine* bad = avs_engine_create(Json{{"face", "viseme.XX.jaw 1\n"}}.dump().c_str());
  CHECK_THAT(std::string(avs_engine_error(bad)), Catch::Contains("unknown viseme"));
  CHECK(avs_engine_frame(bad, 0, 10, 10) == nullptr);
  CHECK(avs_engine_receive(bad, "{}", 2, 0) == -1);
  avs_engine_destroy(bad);
  for (const char* wrong : {"not json", "[1]", R"({"motion": "no such motion"})", R"({"colour": 1})",
                            R"({"clock": {"window": -1}})", R"({"kept_utterances": 1e30})"}) {
    avs_engine* e = avs_engine_create(wrong);
    INFO(wrong);
    CHECK(std::string(avs_engine_error(e)) != "");
    avs_engine_destroy(e);
  }
  CHECK(std::string(avs_engine_error(nullptr)) != "");
  CHECK(avs_engine_receive(nullptr, "{}", 2, 0) == -1);

  avs_engine* h = avs_engine_create(config("spring").c_str());
  REQUIRE(std::string(avs_engine_error(h)) == "");
  avs_engine_connected(h, 0);
  const auto refused = [&](const std::string& message, const char* why) {
    INFO(message);
    CHECK(avs_engine_receive(h, message.data(), message.size(), 0) == -1);
    CHECK_THAT(std::string(avs_engine_error(h)), Catch::Contains(why));
  };
  refused("{\"welcome\": ", "not JSON");
  refused("{}", "empty Envelope");
  refused(R"({"anchor": {}, "timeline": {}})", "two messages");
  refused(R"({"anchor": {"position": "99999999999999999999"}})", "outside its type");
  refused(R"({"anchor": {"position": 1.5}})", "not an integer");
  refused(R"({"anchor": {"utterance": -1}})", "outside its type");
  refused(R"({"timeline": {"utterance": "1", "end": "100", "visemes": [{"viseme": "nonsense"}]}})", "unknown viseme");
  CHECK(std::string(avs_engine_last_chunk_outcome(h)) == "invalid");
  // Items out of order: the model's rules refuse the chunk, the display goes on.
  const std::string unsorted = R"({"timeline": {"utterance": "1", "sampleRate": 22050, "end": "100",
      "phonemes": [{"ipa": "a", "start": "50", "duration": "50"}, {"ipa": "b", "duration": "50"}]}})";
  CHECK(avs_engine_receive(h, unsorted.data(), unsorted.size(), 0) == 0);
  CHECK(std::string(avs_engine_last_chunk_outcome(h)) == "invalid");
  // An unknown state or emotion is the default one, as protobuf reads a newer peer's value.
  const std::string odd = R"({"anchor": {"utterance": "1", "state": "PLAYBACK_NONSENSE"}})";
  CHECK(avs_engine_receive(h, odd.data(), odd.size(), 0) == 0);
  double pose[animation::kPoseParamCount] = {};
  CHECK(avs_engine_paint_pose(h, pose, animation::kPoseParamCount, 0, 0) == nullptr);
  CHECK(avs_engine_paint_pose(h, pose, 3, 10, 10) == nullptr);
  CHECK(avs_engine_frame(h, std::numeric_limits<std::int64_t>::max(), 64, 48) != nullptr);
  CHECK(avs_engine_view_json(h, std::numeric_limits<std::int64_t>::min())[0] == '{');
  char tiny[4];
  CHECK(avs_engine_take_outgoing(h, 0, tiny, sizeof tiny) > sizeof tiny);  // the hello, kept
  CHECK(avs_engine_take_outgoing(h, 0, nullptr, 0) > sizeof tiny);
  CHECK(avs_engine_request(h, "[]") == 0);
  CHECK(avs_engine_request(h, R"({"getStatus": {}})") == 1);
  // A refusal of the hello fails the connection until the next one.
  refused(R"({"error": {"code": "ERROR_UNAUTHORIZED", "message": "wrong token"}})", "wrong token");
  std::string last_event;
  for (std::string e; !(e = avs_engine_next_event(h)).empty();) last_event = e;
  CHECK_THAT(last_event, Catch::Contains("refused"));
  refused(R"({"welcome": {}})", "failed");
  avs_engine_connected(h, 0);
  CHECK(avs_engine_receive(h, R"({"welcome": {}})", 15, 0) == 0);
  avs_engine_destroy(h);
}
