// The face's life (client/core/life/, client/display/head_projection.hpp): the head moves with
// the voice, the eyes look and return, blinks fall in pauses; the same on every display, and
// drawn without the mouth leaving the face or the eyes their sockets.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "client/core/frame_composer.hpp"
#include "client/core/life/blinks.hpp"
#include "client/core/life/gaze.hpp"
#include "client/core/life/head_motion.hpp"
#include "client/core/life/voice_pitch.hpp"
#include "client/display/eye_geometry.hpp"
#include "client/display/face_painter.hpp"
#include "client/display/head_geometry.hpp"
#include "client/display/head_projection.hpp"
#include "client/display/mouth_geometry.hpp"
#include "common/animation/motion_model.hpp"
#include "tests/support/shipped_look.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using animation::PoseParam;

namespace {

constexpr std::uint64_t kSeed = 42;

const char* const kParagraph =
    "The library opens at nine. On weekdays it closes in ten minutes, and on Sundays it stays shut. "
    "Would you like me to reserve a table for you? Our staff were mending the roof all week, so the "
    "upper floor is closed until Monday. Thank you for waiting, and enjoy your visit.";

const test::Rendered& paragraph() {
  static const test::Rendered r = test::render(kParagraph);
  return r;
}

const animation::MotionTunables& tunables() { return test::shipped_face().tunables(); }

// The pose of a still-speaking utterance `seconds` in, that started at server time 100 s.
animation::Pose pose_at(const FrameComposer& composer, const UtteranceTimeline& t, double seconds,
                        std::uint64_t seed = kSeed) {
  return composer.compose_at(&t, seconds * t.sample_rate(), {}, LifeClock(100 + seconds, seed)).pose;
}

// Whether `p` lies inside the closed polygon `outline` (even-odd rule).
bool inside(const std::vector<display::FPoint>& outline, display::FPoint p) {
  bool in = false;
  for (std::size_t i = 0, j = outline.size() - 1; i < outline.size(); j = i++) {
    const auto& a = outline[i];
    const auto& b = outline[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

// A strip's outline, a then b backwards, each point through `project`.
std::vector<display::FPoint> outline_of(const display::Strip& s, const display::HeadProjection& project) {
  std::vector<display::FPoint> out;
  for (const auto& p : s.a) out.push_back(project(p));
  for (auto it = s.b.rbegin(); it != s.b.rend(); ++it) out.push_back(project(*it));
  return out;
}

}  // namespace

TEST_CASE("the head follows the voice's pitch while speaking") {
  const auto& t = paragraph().timeline;
  REQUIRE(!t.prosody().empty());
  const auto motion = animation::make_motion_model("coarticulation", test::shipped_face());
  const FrameComposer composer(*motion);
  std::vector<double> head, pitch, yaw, roll;
  const double seconds = static_cast<double>(t.covered_end()) / t.sample_rate();
  for (double s = 0.5; s < seconds - 0.5; s += 0.02) {
    const life::SmoothedPitch voice = life::smoothed_pitch(t, s * t.sample_rate(), 0.09 * t.sample_rate());
    if (voice.voicing < 0.5) continue;
    const animation::Pose p = pose_at(composer, t, s);
    head.push_back(p[PoseParam::head_pitch] * animation::kHeadPitchRangeDeg);
    yaw.push_back(p[PoseParam::head_yaw] * animation::kHeadYawRangeDeg);
    roll.push_back(p[PoseParam::head_roll] * animation::kHeadRollRangeDeg);
    pitch.push_back(voice.semitones);
  }
  REQUIRE(head.size() > 200);
  // Where the voice is highest (its top quarter of frames) the head is higher than where it
  // is lowest (its bottom quarter), nods, settles, questions and drift notwithstanding
  // (the suite's life step gives the correlation).
  std::vector<double> sorted = pitch;
  std::sort(sorted.begin(), sorted.end());
  const double low = sorted[sorted.size() / 4], high = sorted[sorted.size() * 3 / 4];
  double head_high = 0, head_low = 0;
  int n_high = 0, n_low = 0;
  for (std::size_t i = 0; i < pitch.size(); ++i) {
    if (pitch[i] >= high) head_high += head[i], ++n_high;
    if (pitch[i] <= low) head_low += head[i], ++n_low;
  }
  CHECK(head_high / n_high - head_low / n_low > 1.0);
  // A few degrees either way, as people's heads move while they talk; never near the limits.
  const auto [lowest, highest] = std::minmax_element(head.begin(), head.end());
  CHECK(*highest - *lowest > 2);
  CHECK(*highest - *lowest < 20);
  const auto [left, right] = std::minmax_element(yaw.begin(), yaw.end());
  CHECK(*right - *left > 1);
  CHECK(*right - *left < 15);
}

TEST_CASE("nods fall on pitch accents, the head rises and tilts on a question") {
  const auto& t = paragraph().timeline;
  const double rate = t.sample_rate();
  int nodding = 0;
  for (SampleIndex p = 0; p < t.covered_end(); p += 220) nodding += life::nods(tunables(), t, static_cast<double>(p)) < -1;
  CHECK(nodding > 10);  // frames 10 ms apart a nod is more than a degree deep
  // Inside the question (the second sentence is "Would you like ...").
  const SentenceStart* question = nullptr;
  for (const auto& s : t.sentences())
    if (s.question) question = &s;
  REQUIRE(question);
  const auto motion = animation::make_motion_model("coarticulation", test::shipped_face());
  const life::LifeMoment m{100, kSeed, &t, static_cast<double>(question->start) + 0.6 * rate};
  const life::LifeMoment before{100, kSeed, &t, static_cast<double>(question->start) - 0.05 * rate};
  CHECK(life::head_motion(tunables(), m).roll_deg - life::head_motion(tunables(), before).roll_deg > 1.5);
}

TEST_CASE("every display of a server shows the same head, eyes and blink at the same instant") {
  const auto& t = paragraph().timeline;
  const auto motion = animation::make_motion_model("coarticulation", test::shipped_face());
  const FrameComposer a(*motion), b(*motion);
  for (double s = 0; s < 6; s += 0.137) {
    const animation::Pose pa = pose_at(a, t, s), pb = pose_at(b, t, s);
    CHECK(pa == pb);
  }
  // Two displays whose clocks disagree by 3.7 s see the same server instant the same.
  DisplayModel one, other;
  for (DisplayModel* m : {&one, &other}) {
    m->set_life_seed(kSeed);
    REQUIRE(m->add_timeline(t.id(), t.sample_rate(), t.as_chunk()) == ChunkOutcome::started);
  }
  const std::int64_t offset = 3'700'000'000;
  for (int i = 0; i < 8; ++i) {
    const std::int64_t local = 1'000'000'000 + i * 100'000'000;
    one.add_clock_sample({local, local + 50'000 + 5'000'000'000, local + 60'000 + 5'000'000'000, local + 110'000});
    other.add_clock_sample({local + offset, local + 50'000 + 5'000'000'000, local + 60'000 + 5'000'000'000,
                            local + offset + 110'000});
  }
  const AudioAnchor anchor{from_ns(6'000'000'000), t.id(), 0, 22'050'000, PlaybackState::playing, AudioAnchor::Reason::started};
  one.add_anchor(anchor);
  other.add_anchor(anchor);
  for (double s = 0.1; s < 5; s += 0.31) {
    const auto local = static_cast<std::int64_t>(1e9 + s * 1e9 + 1e9);
    const SpeechView va = one.view(local_from_ns(local)), vb = other.view(local_from_ns(local + offset));
    REQUIRE(va.clock_ready);
    const animation::Pose pa = a.compose(va, 0).pose, pb = b.compose(vb, 99).pose;
    for (const auto param : animation::all_params()) CHECK(pa[param] == Approx(pb[param]).margin(1e-6));
  }
}

TEST_CASE("blinks fall in pauses while speaking, at about a conversation's rate") {
  const auto& t = paragraph().timeline;
  const double rate = t.sample_rate();
  int blinks = 0, in_pauses = 0;
  bool closing = false;
  for (SampleIndex p = 0; p < t.covered_end(); p += 44) {
    const life::LifeMoment m{100 + static_cast<double>(p) / rate, kSeed, &t, static_cast<double>(p)};
    const double b = life::blink(tunables(), m, true);
    if (b > 0.05 && !closing) {
      ++blinks;
      const PhonemeSegment* at = t.phoneme_at(p);
      in_pauses += !at || at->is_pause();
    }
    closing = b > 0.05;
  }
  const double minutes = static_cast<double>(t.covered_end()) / rate / 60;
  CHECK(blinks == in_pauses);
  CHECK(blinks / minutes > 10);
  CHECK(blinks / minutes < 45);
  // The lid closes faster than it opens.
  CHECK(life::lid_closure(tunables(), 0.2) > life::lid_closure(tunables(), 0.8));
}

TEST_CASE("the eyes jump between fixations, look away as speech starts and come back before it ends") {
  const auto& t = paragraph().timeline;
  const double rate = t.sample_rate();
  const double end = static_cast<double>(t.covered_end()) / rate;
  int moving = 0, frames = 0;
  life::Gaze last;
  for (double s = 0; s < end; s += 0.005, ++frames) {
    const life::Gaze g = life::gaze(tunables(), {100 + s, kSeed, &t, s * rate});
    moving += std::hypot(g.yaw_deg - last.yaw_deg, g.pitch_deg - last.pitch_deg) > 0.01;
    last = g;
  }
  CHECK(moving < 0.1 * frames);  // still between saccades
  // Away from the viewer just after the start; back near the end.
  const life::Gaze away = life::gaze(tunables(), {100.5, kSeed, &t, 0.5 * rate});
  const life::Gaze back = life::gaze(tunables(), {100 + end - 0.2, kSeed, &t, (end - 0.2) * rate});
  CHECK(std::hypot(away.yaw_deg, away.pitch_deg) > tunables().aversion - tunables().gaze_wander * 1.2);
  CHECK(std::hypot(back.yaw_deg, back.pitch_deg) < tunables().gaze_wander * 1.2);
  // The eyes hold the gaze while the head turns: eye-in-head is the gaze less the head.
  const auto motion = animation::make_motion_model("coarticulation", test::shipped_face());
  const FrameComposer composer(*motion);
  const animation::Pose p = pose_at(composer, t, 0.5);
  CHECK(p[PoseParam::gaze_yaw] * animation::kGazeYawRangeDeg + p[PoseParam::head_yaw] * animation::kHeadYawRangeDeg ==
        Approx(away.yaw_deg).margin(1e-6));
}

TEST_CASE("SSML asks for a nod and a shake; a look request turns the eyes and part of the head") {
  UtteranceTimeline t(9, 22050);
  TimelineChunk c;
  c.end = 22050 * 3;
  c.final = true;
  c.phonemes = {{"", 0, 22050 * 3, 0}};
  c.visemes = {{Viseme::sil, 0, 22050 * 3, 0}};
  c.marks = {{"nod", 22050 / 2}, {"shake", 22050 * 2}};
  t.append(c);
  const double rate = 22050;
  const double len = tunables().gesture_length;
  CHECK(life::gestures(tunables(), t, rate * (0.5 + len / 2)).pitch_deg == Approx(-tunables().gesture_nod));
  CHECK(life::gestures(tunables(), t, rate * 0.4).pitch_deg == 0);
  double widest = 0;
  for (double s = 2; s < 2 + len; s += 0.01) widest = std::max(widest, std::abs(life::gestures(tunables(), t, s * rate).yaw_deg));
  CHECK(widest > 0.8 * tunables().gesture_shake);
  CHECK(widest <= tunables().gesture_shake);
  // Looking 30 degrees to the left: the eyes and the head together point there.
  const auto motion = animation::make_motion_model("coarticulation", test::shipped_face());
  const FrameComposer composer(*motion);
  const animation::Pose p = composer.compose_at(nullptr, 0, {}, LifeClock(50, kSeed), {30, 0}).pose;
  const animation::Pose ahead = composer.compose_at(nullptr, 0, {}, LifeClock(50, kSeed)).pose;
  const auto world = [](const animation::Pose& q) {
    return q[PoseParam::gaze_yaw] * animation::kGazeYawRangeDeg + q[PoseParam::head_yaw] * animation::kHeadYawRangeDeg;
  };
  CHECK(world(p) - world(ahead) == Approx(30).margin(1e-6));
  CHECK((p[PoseParam::head_yaw] - ahead[PoseParam::head_yaw]) * animation::kHeadYawRangeDeg ==
        Approx(30 * tunables().look_head_share));
}

TEST_CASE("still: the head and eyes stay straight ahead") {
  const auto& t = paragraph().timeline;
  const auto motion = animation::make_motion_model("coarticulation", test::shipped_face());
  const FrameComposer still(*motion, life::LifeLayer(true));
  for (double s = 0; s < 4; s += 0.1) {
    const animation::Pose p = pose_at(still, t, s);
    for (const auto param : {PoseParam::head_yaw, PoseParam::head_pitch, PoseParam::head_roll, PoseParam::head_rise,
                             PoseParam::gaze_yaw, PoseParam::gaze_pitch})
      CHECK(p[param] == 0);
  }
}

TEST_CASE("the mouth stays on the face and the eyes in their sockets at every head turn and gaze") {
  const display::FaceLook look = test::shipped_look();
  int checked = 0;
  for (double yaw = -1; yaw <= 1; yaw += 0.25)
    for (double pitch = -1; pitch <= 1; pitch += 0.5)
      for (double roll : {-1.0, 0.0, 1.0})
        for (double gaze : {-1.0, 0.0, 1.0}) {
          animation::Pose pose = test::shipped_face().viseme_pose(Viseme::aa);
          pose[PoseParam::head_yaw] = yaw;
          pose[PoseParam::head_pitch] = pitch;
          pose[PoseParam::head_roll] = roll;
          pose[PoseParam::head_rise] = pitch;
          pose[PoseParam::gaze_yaw] = gaze;
          pose[PoseParam::gaze_pitch] = -gaze;
          const display::HeadProjection project(pose, look);
          const auto head = outline_of(display::head_outlines(pose, look).outline, project);
          const display::MouthOutlines mouth = display::mouth_outlines(pose, look);
          for (const auto* lip : {&mouth.upper_lip, &mouth.lower_lip})
            for (const auto* edge : {&lip->a, &lip->b})
              for (const auto& point : *edge) CHECK(inside(head, project(point)));
          for (const auto side : {display::Side::left, display::Side::right}) {
            const display::EyeOutlines eye = display::eye_outlines(pose, look, side);
            CHECK(inside(outline_of(eye.white, project), project(eye.iris.centre)));
            CHECK(inside(head, project(eye.iris.centre)));
          }
          ++checked;
        }
  CHECK(checked == 9 * 5 * 3 * 3);
}

TEST_CASE("a turned head is drawn turned; a straight one as before") {
  const display::FaceLook look = test::shipped_look();
  display::FacePainter painter(look);
  const int w = 320, h = 240;
  std::vector<std::uint8_t> still(static_cast<std::size_t>(w * h * 4)), turned(still.size()), again(still.size());
  const display::Canvas a{still.data(), w * 4, w, h}, b{turned.data(), w * 4, w, h}, c{again.data(), w * 4, w, h};
  animation::Pose pose = test::shipped_face().rest();
  painter.paint(a, pose);
  pose[PoseParam::head_yaw] = 0.8;
  painter.paint(b, pose);
  CHECK(still != turned);
  // The mouth moves towards the turn (the face's own left, the viewer's right).
  const auto lips_x = [&](const std::vector<std::uint8_t>& px) {
    double sum = 0;
    int count = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::uint8_t* p = &px[static_cast<std::size_t>((y * w + x) * 4)];
        if (std::abs(p[0] - look.upper_lip.r) + std::abs(p[1] - look.upper_lip.g) + std::abs(p[2] - look.upper_lip.b) < 40) {
          sum += x;
          ++count;
        }
      }
    REQUIRE(count > 20);
    return sum / count;
  };
  CHECK(lips_x(turned) > lips_x(still) + 3);
  pose[PoseParam::head_yaw] = 0;
  painter.paint(c, pose);
  CHECK(still == again);
}
