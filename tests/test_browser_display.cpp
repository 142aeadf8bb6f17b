// The browser display's C++ half, natively (the same sources the page runs as WebAssembly):
// the face reaches it as text without losing a bit; fed through its C interface as the
// page feeds it (strings and doubles from the protocol's JSON), it shows what the native
// display's core shows for the same messages, pose for pose; and it paints the native
// renderer's pixels, byte for byte. Bad input through the C interface is an error it
// reports, never a crash.
// ctest-labels: unit;display;web
// ctest-link: avspeech_browser_display;avspeech_face_render
// ctest-env: ASAN_OPTIONS=detect_leaks=0:halt_on_error=1
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "client/core/frame_composer.hpp"
#include "client/display/face_renderer.hpp"
#include "client/web/browser_display.hpp"
#include "common/animation/face_text.hpp"
#include "common/data_files.hpp"

using namespace avspeech;

// The C interface (browser_exports.cpp), as the page's cwrap declarations see it.
struct Handle;
extern "C" {
Handle* avs_create(const char* face_text, const char* motion);
void avs_destroy(Handle* h);
int avs_ok(Handle* h);
const char* avs_error(Handle* h);
void avs_connection(Handle* h, int state);
void avs_clock_sample(Handle* h, double t1, double t2, double t3, double t4);
int avs_anchor(Handle* h, double server_ns, double utterance, double position, double rate_millihertz,
               const char* state, const char* reason);
void avs_chunk_begin(Handle* h, double begin, double end, int final);
void avs_chunk_phoneme(Handle* h, const char* ipa, double start, double duration, double closure);
int avs_chunk_viseme(Handle* h, const char* viseme, double start, double duration, double phoneme);
int avs_chunk_add(Handle* h, double utterance, int sample_rate);
int avs_expression(Handle* h, const char* emotion, double intensity);
const std::uint8_t* avs_frame(Handle* h, double local_ns, int width, int height);
const char* avs_frame_log_line(Handle* h, double local_ns, int sample_rate);
double avs_pose(Handle* h, int param);
const std::uint8_t* avs_paint_pose(Handle* h, const double* pose, int width, int height);
}

namespace {

const animation::FaceModel& default_face() {
  static const animation::FaceModel face = animation::FaceModel::load(find_data_file("faces/default.json"));
  return face;
}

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

}  // namespace

TEST_CASE("the face as text reads back as the same face, to the last bit") {
  const auto& face = default_face();
  const std::string text = animation::face_text(face);
  const animation::FaceModel again(animation::face_parts_from_text(text), "text");
  CHECK(animation::face_text(again) == text);
  for (const Viseme v : all_visemes())
    for (const auto p : animation::all_params()) CHECK(again.viseme_pose(v)[p] == face.viseme_pose(v)[p]);
  CHECK(again.tunables().lip_spring_omega == face.tunables().lip_spring_omega);
  CHECK(again.look_colours() == face.look_colours());
  CHECK(again.look_proportions() == face.look_proportions());
}

TEST_CASE("a face text with an unknown key or a bad number is refused with its line") {
  const std::string good = animation::face_text(default_face());
  CHECK_THROWS_WITH(animation::face_parts_from_text(good + "viseme.XX.jaw 0.5\n"), Catch::Contains("unknown viseme"));
  CHECK_THROWS_WITH(animation::face_parts_from_text(good + "motion.nonsense 1\n"), Catch::Contains("unknown motion"));
  CHECK_THROWS_WITH(animation::face_parts_from_text("viseme.aa.jaw half\n"), Catch::Contains("line 1"));
  CHECK_THROWS_WITH(animation::face_parts_from_text("colour.skin.x #fff\n"), Catch::Contains("unknown key"));
  // A value out of range is the face model's to refuse, as for a face file.
  std::string out_of_range = good + "viseme.aa.jaw 7\n";
  CHECK_THROWS(animation::FaceModel(animation::face_parts_from_text(out_of_range), "text"));
}

TEST_CASE("fed through the C interface, the browser display shows what the native core shows") {
  const std::string text = animation::face_text(default_face());
  Handle* h = avs_create(text.c_str(), "coarticulation");
  REQUIRE(avs_ok(h) == 1);

  // The native display's core, fed the same messages.
  DisplayModel native;
  const auto motion = animation::make_motion_model("coarticulation", default_face());
  const ExpressionLayer expression;
  const FrameComposer composer(*motion, expression);

  // Server clock = local + 5 s; an anchor starting utterance 3 at server 10 s.
  const double offset = 5e9;
  avs_connection(h, 1);
  native.on_connected();
  for (int i = 0; i < 8; ++i) {
    const double t1 = 1e9 + i * 1e6;
    avs_clock_sample(h, t1, t1 + offset + 100, t1 + offset + 200, t1 + 300);
    native.add_clock_sample({static_cast<std::int64_t>(t1), static_cast<std::int64_t>(t1 + offset + 100),
                             static_cast<std::int64_t>(t1 + offset + 200), static_cast<std::int64_t>(t1 + 300)});
  }
  REQUIRE(avs_anchor(h, 10e9, 3, 0, 22050000, "PLAYBACK_PLAYING", "ANCHOR_STARTED") == 1);
  AudioAnchor anchor;
  anchor.server_time = from_ns(10'000'000'000);
  anchor.utterance = 3;
  anchor.rate_millihertz = 22'050'000;
  anchor.state = PlaybackState::playing;
  anchor.reason = AudioAnchor::Reason::started;
  native.add_anchor(anchor);

  const TimelineChunk chunk = three_phonemes();
  avs_chunk_begin(h, 0, 6615, 1);
  for (const auto& p : chunk.phonemes) avs_chunk_phoneme(h, p.ipa.c_str(), p.start, p.duration, p.closure);
  for (const auto& v : chunk.visemes)
    REQUIRE(avs_chunk_viseme(h, std::string(viseme_name(v.viseme)).c_str(), v.start, v.duration, v.phoneme) == 1);
  CHECK(avs_chunk_add(h, 3, 22050) == static_cast<int>(ChunkOutcome::started));
  CHECK(native.add_timeline(3, 22050, chunk) == ChunkOutcome::started);

  // Frames across the utterance: local 5.0 s is server 10.0 s, the utterance's start.
  for (double local_ms = 4990; local_ms < 5320; local_ms += 16.7) {
    const double local_ns = local_ms * 1e6;
    REQUIRE(avs_frame(h, local_ns, 0, 0) == nullptr);  // composed, not painted
    const auto view = native.view(local_from_ns(static_cast<std::int64_t>(local_ns)));
    const Frame frame = composer.compose(view, local_ns * 1e-9);
    for (const auto p : animation::all_params())
      CHECK(avs_pose(h, static_cast<int>(p)) == frame.pose[p]);
    const std::string line = avs_frame_log_line(h, local_ns, 22050);
    CHECK_THAT(line, Catch::Contains("\"viseme\":\"" + std::string(viseme_name(frame.viseme)) + "\""));
    CHECK_THAT(line, Catch::Contains("\"position\":" + std::to_string(frame.position) + ","));
  }
  avs_destroy(h);
}

TEST_CASE("the browser display paints the native renderer's pixels") {
  const std::string text = animation::face_text(default_face());
  Handle* h = avs_create(text.c_str(), "coarticulation");
  REQUIRE(avs_ok(h) == 1);
  display::OffscreenFace native(320, 240, display::look_of(default_face()));
  for (const Viseme v : {Viseme::sil, Viseme::PP, Viseme::aa, Viseme::ou, Viseme::FF}) {
    const animation::Pose& pose = default_face().viseme_pose(v);
    double values[animation::kPoseParamCount];
    for (const auto p : animation::all_params()) values[static_cast<std::size_t>(p)] = pose[p];
    const std::uint8_t* pixels = avs_paint_pose(h, values, 320, 240);
    REQUIRE(pixels != nullptr);
    native.render(pose);
    std::size_t differing = 0;
    for (int y = 0; y < 240; ++y)
      differing += std::memcmp(pixels + y * 320 * 4, native.pixels().data() + y * native.pitch(), 320 * 4) != 0;
    INFO("viseme " << viseme_name(v));
    CHECK(differing == 0);
  }
  avs_destroy(h);
}

TEST_CASE("painted over its last frame, the face is the whole paint's, byte for byte") {
  // Frames that move every part (jaw, lips, blinks, brows) one after another, at two sizes,
  // as the browser display paints them (paint_over_last into one image) and painted whole.
  const display::FaceLook look = display::look_of(default_face());
  display::FacePainter over_last(look), whole(look);
  std::vector<animation::Pose> poses;
  for (const Viseme v : {Viseme::sil, Viseme::aa, Viseme::PP, Viseme::ou, Viseme::FF, Viseme::E, Viseme::TH, Viseme::sil})
    poses.push_back(default_face().viseme_pose(v));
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
  Handle* bad = avs_create("viseme.XX.jaw 1\n", "coarticulation");
  CHECK(avs_ok(bad) == 0);
  CHECK_THAT(std::string(avs_error(bad)), Catch::Contains("unknown viseme"));
  CHECK(avs_frame(bad, 0, 10, 10) == nullptr);
  avs_destroy(bad);

  const std::string text = animation::face_text(default_face());
  Handle* h = avs_create(text.c_str(), "no such motion");
  CHECK(avs_ok(h) == 0);
  avs_destroy(h);

  h = avs_create(text.c_str(), "spring");
  REQUIRE(avs_ok(h) == 1);
  CHECK(avs_anchor(h, 1, 1, 0, 22050000, "PLAYBACK_NONSENSE", "ANCHOR_STARTED") == 0);
  CHECK_THAT(std::string(avs_error(h)), Catch::Contains("PLAYBACK_NONSENSE"));
  CHECK(avs_expression(h, "EMOTION_BORED", 1) == 0);
  avs_chunk_begin(h, 0, 100, 0);
  CHECK(avs_chunk_viseme(h, "nonsense", 0, 100, 0) == 0);
  // Items out of order: the model's rules refuse the chunk, the display goes on.
  avs_chunk_phoneme(h, "a", 50, 50, 0);
  avs_chunk_phoneme(h, "b", 0, 50, 0);
  CHECK(avs_chunk_add(h, 1, 22050) == static_cast<int>(ChunkOutcome::invalid));
  double pose[animation::kPoseParamCount] = {};
  CHECK(avs_paint_pose(h, pose, 0, 0) == nullptr);
  CHECK(avs_frame(h, 1e9, 64, 48) != nullptr);
  avs_destroy(h);
}
