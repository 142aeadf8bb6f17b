// Mouth motion: the patent's worked example through every motion model, the articulation
// rules, purity (a late frame equals an on-time one), and the face data file.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/util/json_util.h>

#include "avspeech/v1/face.pb.h"
#include "common/animation/articulation_rules.hpp"
#include "common/animation/face_model.hpp"
#include "common/animation/face_text.hpp"
#include "common/animation/motion_model.hpp"
#include "common/animation/spring_motion.hpp"
#include "common/data_files.hpp"
#include "common/proto_json.hpp"
#include "common/timeline.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using namespace avspeech::animation;

namespace {

constexpr int kRate = 22050;
SampleIndex ms(double v) { return ms_to_samples(v, kRate); }

struct Unit {
  const char* ipa;
  Viseme viseme;
  double duration_ms;
  double closure_ms = 0;           // a stop: its closure (viseme) comes first, then its release
  Viseme release = Viseme::sil;    // ... showing this
};

// One final chunk from units laid end to end from `offset_ms`; "" is a pause (sil).
UtteranceTimeline make_timeline(const std::vector<Unit>& units, double offset_ms = 0) {
  UtteranceTimeline t(1, kRate);
  TimelineChunk c;
  double start = offset_ms;
  for (std::size_t i = 0; i < units.size(); ++i) {
    const Unit& u = units[i];
    const SampleIndex s = ms(start), e = ms(start + u.duration_ms), r = ms(start + u.closure_ms);
    const auto index = static_cast<std::uint32_t>(i);
    c.phonemes.push_back({u.ipa, s, e - s, r - s});
    if (u.closure_ms > 0) {
      c.visemes.push_back({u.viseme, s, r - s, index});
      c.visemes.push_back({u.release, r, e - r, index});
    } else {
      c.visemes.push_back({u.viseme, s, e - s, index});
    }
    start += u.duration_ms;
  }
  c.end = ms(start);
  c.final = true;
  t.append(c);
  return t;
}

// US 5,657,426, FIG. 5: "First, a few practice questions": F 58 ms, RR 109 ms, S 147 ms, T 90 ms.
UtteranceTimeline patent_example(double offset_ms = 0) {
  return make_timeline({{"f", Viseme::FF, 58}, {"ɹ", Viseme::RR, 109}, {"s", Viseme::SS, 147}, {"t", Viseme::DD, 90}},
                       offset_ms);
}

// The engine's timeline of "stop it, five" (en-us), rounded: a leading pause, each stop's
// closure (silence) and release as spans of their own (p's release shows the vowel after
// it), a clause pause and the final pause.
UtteranceTimeline espeak_like() {
  return make_timeline({{"", Viseme::sil, 50},
                        {"s", Viseme::SS, 90},
                        {"t", Viseme::DD, 50, 30, Viseme::DD},
                        {"ɑː", Viseme::aa, 140},
                        {"p", Viseme::PP, 70, 40, Viseme::ih},
                        {"ɪ", Viseme::ih, 70},
                        {"t", Viseme::DD, 60, 40, Viseme::DD},
                        {"", Viseme::sil, 180},
                        {"f", Viseme::FF, 80},
                        {"a", Viseme::aa, 110},
                        {"ɪ", Viseme::ih, 70},
                        {"v", Viseme::FF, 60},
                        {"", Viseme::sil, 300}});
}

Pose at(const MotionModel& m, const UtteranceTimeline& t, double when_ms) { return m.evaluate(&t, ms(when_ms)); }

std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("avspeech-test-face-" + name + ".json");
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("the default face file has a pose for all 15 visemes and all 7 expressions") {
  const FaceModel& face = test::shipped_face();
  CHECK(face.name() == "default");
  CHECK(face.viseme_pose(Viseme::PP)[PoseParam::lip_closure] == 1.0);
  CHECK(face.viseme_pose(Viseme::FF)[PoseParam::lower_lip_tuck] == 1.0);
  CHECK(face.viseme_pose(Viseme::aa)[PoseParam::jaw] == 1.0);
  CHECK(face.viseme_pose(Viseme::ou)[PoseParam::spread] == -1.0);
  CHECK(face.dominance(Viseme::PP).lips == 1.0);
  CHECK(face.dominance(Viseme::PP).jaw == 0.7);
  CHECK(face.dominance(Viseme::sil).jaw == Approx(0.05));
  // Every viseme but sil differs from the rest pose, and no two are the same.
  for (Viseme a : all_visemes())
    for (Viseme b : all_visemes())
      if (a != b) CHECK(face.viseme_pose(a) != face.viseme_pose(b));
  CHECK(face.expression_offset(Expression::neutral) == Pose{});
  CHECK(face.expression_offset(Expression::happy)[PoseParam::mouth_corners] > 0);
  CHECK(face.expression_offset(Expression::sad)[PoseParam::mouth_corners] < 0);
  CHECK(face.expression_offset(Expression::surprised)[PoseParam::brow_raise] > 0);
  CHECK(face.expression_offset(Expression::angry)[PoseParam::brow_furrow] > 0);
  for (auto name : {"neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised"})
    CHECK(expression_from_name(name).has_value());
  // Expression offsets add to speech and stay in range.
  const Pose smiling = face.with_expression(face.viseme_pose(Viseme::ih), Expression::happy, 1.0);
  CHECK(smiling[PoseParam::spread] == Approx(0.95));
  CHECK(smiling[PoseParam::mouth_corners] == Approx(0.6));
  const Pose surprised = face.with_expression(face.viseme_pose(Viseme::aa), Expression::surprised, 1.0);
  CHECK(surprised[PoseParam::jaw] == 1.0);  // clamped
  CHECK(face.tunables().min_shape == Approx(0.070));
  CHECK(face.tunables().lip_spring_omega == 100);
}

TEST_CASE("a bad face file gives a clear error naming the file and the problem") {
  const FaceModel& good = test::shipped_face();
  (void)good;
  auto error_of = [](const std::string& name, const std::string& text) {
    const auto path = write_temp(name, text);
    std::string message;
    try {
      FaceModel::load(path, AVSPEECH_SOURCE_DATA_DIR);
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
    std::filesystem::remove(path);
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    return message;
  };
  // A minimal valid face to break in one place at a time.
  auto face_json = [](const std::string& extra_viseme, const std::string& skip, const std::string& motion) {
    std::string v;
    for (Viseme vis : all_visemes()) {
      const std::string name(viseme_name(vis));
      if (name == skip) continue;
      v += "{\"viseme\": \"" + name + "\", \"pose\": {\"jaw\": 0.1}, \"lip_dominance\": 0.5, \"jaw_dominance\": 0.5},";
    }
    v += extra_viseme;
    if (v.back() == ',') v.pop_back();
    std::string e;
    for (auto name : {"neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised"})
      e += std::string(e.empty() ? "" : ",") + "{\"expression\": \"" + name + "\"}";
    return "{\"name\": \"t\", \"visemes\": [" + v + "], \"expressions\": [" + e + "], \"motion\": {" + motion + "}}";
  };
  const auto ok = write_temp("ok", face_json("", "", "\"min_shape_ms\": 50"));
  const FaceModel custom = FaceModel::load(ok, AVSPEECH_SOURCE_DATA_DIR);
  CHECK(custom.tunables().min_shape == Approx(0.050));
  // Absent: the default face's, every one of them.
  for (const auto& f : motion_tunable_fields())
    if (f.name != "min_shape") CHECK(custom.tunables().*f.field == test::shipped_face().tunables().*f.field);
  std::filesystem::remove(ok);

  CHECK_THAT(error_of("syntax", "{\"visemes\": [ oops"), Catch::Contains("not a valid avspeech.v1.Face"));
  CHECK_THAT(error_of("field", "{\"viseme_table\": []}"), Catch::Contains("not a valid avspeech.v1.Face"));
  CHECK_THAT(error_of("missing", face_json("", "PP", "")), Catch::Contains("no pose for viseme PP"));
  CHECK_THAT(error_of("unknown",
                      face_json("{\"viseme\": \"XX\", \"lip_dominance\": 1, \"jaw_dominance\": 1}", "", "")),
             Catch::Contains("unknown viseme \"XX\""));
  CHECK_THAT(error_of("twice", face_json("{\"viseme\": \"aa\", \"lip_dominance\": 1, \"jaw_dominance\": 1}", "", "")),
             Catch::Contains("viseme aa is given twice"));
  std::string range = face_json("", "", "");
  range.replace(range.find("\"jaw\": 0.1"), 10, "\"jaw\": 1.5");
  CHECK_THAT(error_of("range", range), Catch::Contains("jaw = 1.5 is outside 0..1"));
  std::string dom = face_json("", "", "");
  const std::string lip_dominance = ", \"lip_dominance\": 0.5";
  dom.replace(dom.find(lip_dominance), lip_dominance.size(), "");
  CHECK_THAT(error_of("dominance", dom), Catch::Contains("needs lip_dominance and jaw_dominance"));
  CHECK_THAT(error_of("tunable", face_json("", "", "\"lip_spring_omega\": -3")),
             Catch::Contains("motion.lip_spring_omega = -3"));
  CHECK_THAT(error_of("tunable_ms", face_json("", "", "\"coarticulation_reach_ms\": 0.5")),
             Catch::Contains("motion.coarticulation_reach_ms = 0.5 is outside 1..1000"));
  CHECK_THAT(error_of("blink", face_json("", "", "\"blink_interval_ms\": 1000, \"blink_jitter_ms\": 900")),
             Catch::Contains("must not exceed blink_interval_ms"));
  std::string expr = face_json("", "", "");
  expr.replace(expr.find("{\"expression\": \"sad\"},"), 22, "");
  CHECK_THAT(error_of("expression", expr), Catch::Contains("no offsets for expression sad"));
  CHECK_THROWS_WITH(FaceModel::load("/nonexistent/face.json"), Catch::Contains("cannot open data file"));
}

TEST_CASE("the motion tunables have one home: the default face file, which gives every one") {
  // Every field of face.proto's MotionTunables (but the ignored 5-9) is one the program reads
  // and the default face gives.
  const auto* motion = v1::MotionTunables::descriptor();
  v1::Face face;
  load_json_message(find_data_file("faces/default.json", AVSPEECH_SOURCE_DATA_DIR), face);
  int read = 0;
  for (int i = 0; i < motion->field_count(); ++i) {
    const auto* field = motion->field(i);
    if (field->options().deprecated() || field->type() != google::protobuf::FieldDescriptor::TYPE_DOUBLE) continue;
    INFO("motion." << field->name());
    const auto& fields = motion_tunable_fields();
    CHECK(std::any_of(fields.begin(), fields.end(), [&](const auto& f) { return f.file_name == field->name(); }));
    CHECK(face.motion().GetReflection()->HasField(face.motion(), field));
    ++read;
  }
  CHECK(read == static_cast<int>(motion_tunable_fields().size()));

  // A default face that leaves one out is refused: nothing else holds a value for it.
  const auto dir = std::filesystem::temp_directory_path() / "avspeech-test-default-face";
  std::filesystem::create_directories(dir / "faces");
  face.mutable_motion()->clear_blink_length_ms();
  std::string json;
  REQUIRE(google::protobuf::util::MessageToJsonString(face, &json).ok());
  std::ofstream(dir / "faces" / "default.json") << json;
  CHECK_THROWS_WITH(FaceModel::load_default(dir), Catch::Contains("motion.blink_length_ms is not given"));
  std::filesystem::remove_all(dir);

  // The same for a face text (what the browser gets) without the line.
  std::string text = face_text(test::shipped_face());
  const auto line = text.find("motion.blink_length ");
  REQUIRE(line != std::string::npos);
  text.erase(line, text.find('\n', line) + 1 - line);
  CHECK_THROWS_WITH(FaceModel(face_parts_from_text(text), "text"), Catch::Contains("motion.blink_length_ms is not given"));
}

TEST_CASE("motion models are chosen by name; coarticulation is the default") {
  for (auto name : kMotionModelNames) CHECK(make_motion_model(name, test::shipped_face())->name() == name);
  CHECK(kDefaultMotionModel == "coarticulation");
  CHECK_THROWS_WITH(make_motion_model("bouncy", test::shipped_face()),
                    Catch::Contains("unknown motion model \"bouncy\"") && Catch::Contains("spring"));
}

TEST_CASE("step mode: the patent's frames show F at 30 ms and RR at 62, 88, 125 and 147 ms") {
  const auto t = patent_example();
  const auto step = make_motion_model("step", test::shipped_face());
  const FaceModel& face = test::shipped_face();
  CHECK(at(*step, t, 30) == face.viseme_pose(Viseme::FF));
  for (double frame : {62.0, 88.0, 125.0, 147.0}) {
    INFO("frame at " << frame << " ms");
    CHECK(at(*step, t, frame) == face.viseme_pose(Viseme::RR));
  }
  CHECK(at(*step, t, 200) == face.viseme_pose(Viseme::SS));
  CHECK(at(*step, t, 500) == face.rest());
}

TEST_CASE("cosine mode: at 30 ms the patent's face lies between rest and F, at 147 ms it is near RR") {
  const auto t = patent_example();
  const FaceModel& face = test::shipped_face();
  const Pose& rest = face.rest();
  const Pose& f = face.viseme_pose(Viseme::FF);
  for (auto name : {"cosine", "linear"}) {
    INFO(name);
    const auto model = make_motion_model(name, face);
    const Pose p = at(*model, t, 30);
    for (PoseParam q : all_params()) {
      INFO(param_name(q) << " = " << p[q]);
      CHECK(p[q] >= std::min(rest[q], f[q]) - 1e-12);
      CHECK(p[q] <= std::max(rest[q], f[q]) + 1e-12);
    }
    // Strictly between on the jaw and the lip spread (the tuck is the FF hard rule's).
    CHECK(p[PoseParam::jaw] > rest[PoseParam::jaw]);
    CHECK(p[PoseParam::jaw] < f[PoseParam::jaw]);
    CHECK(p[PoseParam::spread] > rest[PoseParam::spread]);
    CHECK(p[PoseParam::spread] < f[PoseParam::spread]);
    CHECK(p[PoseParam::lower_lip_tuck] == 1.0);
    // Frames at 62..147 ms move from F towards RR, and 147 ms is closer to RR than to F.
    const Pose& rr = face.viseme_pose(Viseme::RR);
    double previous = 1e9;
    for (double frame : {62.0, 88.0, 125.0, 147.0}) {
      const double d = at(*model, t, frame).distance(rr);
      CHECK(d <= previous);
      previous = d;
    }
    CHECK(at(*model, t, 147).distance(rr) < at(*model, t, 147).distance(f));
  }
}

TEST_CASE("every model: a frame after a stall equals the frame an unstalled run draws") {
  const auto t = patent_example();
  for (auto name : kMotionModelNames) {
    INFO(name);
    const auto model = make_motion_model(name, test::shipped_face());
    // The patent's stall: a frame at 30 ms, then nothing until 147 ms.
    (void)at(*model, t, 0);
    (void)at(*model, t, 30);
    const Pose stalled = at(*model, t, 147);
    const auto fresh = make_motion_model(name, test::shipped_face());
    Pose smooth;
    for (double when = 0; when <= 147; when += 16) smooth = at(*fresh, t, when);
    smooth = at(*fresh, t, 147);
    CHECK(stalled == smooth);
    // The patent's own irregular frames (0, 30, 62, 88, 125, 147) land on the same pose too.
    const auto irregular = make_motion_model(name, test::shipped_face());
    for (double when : {0.0, 30.0, 62.0, 88.0, 125.0}) (void)at(*irregular, t, when);
    CHECK(at(*irregular, t, 147) == stalled);
  }
}

TEST_CASE("spring: exact, whatever the frame rate, and equal to integrating the spring finely") {
  const auto t = espeak_like();
  const FaceModel& face = test::shipped_face();
  const auto spring = make_motion_model("spring", face);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> gap(1, 120);
  // Any sequence of evaluations (60 fps, 24 fps, random stalls) gives the same pose at each instant.
  for (double target_ms : {100.0, 260.0, 333.3, 700.0, 1000.0}) {
    std::vector<Pose> seen;
    for (double step_ms : {1000.0 / 60, 1000.0 / 24, 0.0}) {
      double when = 0;
      while (when < target_ms) {
        (void)spring->evaluate_at(&t, when / 1000);
        when += step_ms > 0 ? step_ms : gap(random);
      }
      seen.push_back(spring->evaluate_at(&t, target_ms / 1000));
    }
    CHECK(seen[0] == seen[1]);
    CHECK(seen[0] == seen[2]);
  }
  // The closed form matches the critically damped spring integrated in 0.1 ms steps with the
  // exact discrete update (visemes.md §5.3), on the jaw (no hard rule touches it).
  const MotionTunables& tun = face.tunables();
  const ShapeSchedule schedule = rough_schedule(&t, 0.6, 2.0, 2.0, tun);
  const double omega = tun.jaw_spring_omega;
  const double lead = tun.spring_lead / omega;
  auto target = [&](double time) {
    return face.viseme_pose(schedule.shapes[schedule.index_at(time + lead)].viseme)[PoseParam::jaw];
  };
  const double dt = 0.0001;
  double x = face.rest()[PoseParam::jaw], v = 0;
  double worst = 0;
  for (int i = 0; i < 12000; ++i) {
    const double time = -0.1 + i * dt;
    if (i % 50 == 0) worst = std::max(worst, std::abs(x - spring->evaluate_at(&t, time)[PoseParam::jaw]));
    const double e = x - target(time + dt / 2);
    const double j = (v + omega * e) * dt;
    const double decay = std::exp(-omega * dt);
    const double e2 = (e + j) * decay;
    v = (v - omega * j) * decay;
    x = target(time + dt / 2) + e2;
  }
  INFO("largest difference from fine integration: " << worst);
  CHECK(worst < 0.01);
  // And it moves smoothly: no jumps larger than a spring can make in 1 ms.
  double largest_step = 0;
  Pose previous = spring->evaluate_at(&t, 0);
  for (double when = 0.001; when < 1.4; when += 0.001) {
    const Pose p = spring->evaluate_at(&t, when);
    largest_step = std::max(largest_step, std::abs(p[PoseParam::jaw] - previous[PoseParam::jaw]));
    previous = p;
  }
  CHECK(largest_step < 0.05);
}

TEST_CASE("hard rules: lips shut only while a bilabial sounds, fully, and not before its sound stops") {
  // p's closure is 330..370 ms; m's murmur in "a ma" is 100 ms long.
  const auto t = espeak_like();
  const auto m = make_timeline({{"", Viseme::sil, 100}, {"ə", Viseme::E, 120}, {"m", Viseme::PP, 100}, {"ɑ", Viseme::aa, 200},
                                {"", Viseme::sil, 200}});
  const FaceModel& face = test::shipped_face();
  for (auto name : kMotionModelNames) {
    INFO(name);
    const auto model = make_motion_model(name, face);
    for (const auto& [timeline, from, to] : {std::tuple{&t, 330.0, 370.0}, std::tuple{&m, 220.0, 320.0}}) {
      INFO("bilabial sound " << from << ".." << to << " ms");
      double first_full = -1, max_tuck_f = 0, max_tuck_v = 0;
      for (double when = 0; when < 1400; when += 0.25) {
        const Pose p = at(*model, *timeline, when);
        const double closure = p[PoseParam::lip_closure];
        // Shut (>= 0.8) only inside the bilabial's sound: never on the vowels around it.
        if (closure >= 0.8) {
          INFO("lips shut at " << when << " ms (" << closure << ")");
          CHECK(when >= from);
          CHECK(when <= to);
        }
        if (closure >= 1 - 1e-9 && first_full < 0) first_full = when;
        if (when > 720 && when < 800) max_tuck_f = std::max(max_tuck_f, p[PoseParam::lower_lip_tuck]);
        if (when > 980 && when < 1040) max_tuck_v = std::max(max_tuck_v, p[PoseParam::lower_lip_tuck]);
      }
      // Fully shut during the closure, and only once the sound has stopped.
      CHECK(first_full >= from);
      CHECK(first_full < to);
      if (timeline == &t) {
        CHECK(max_tuck_f >= 1 - 1e-9);
        CHECK(max_tuck_v >= 1 - 1e-9);
      }
    }
  }
}

TEST_CASE("rules: the sound spans stay where the timeline has them; short shapes are lengthened to the minimum") {
  const auto t = espeak_like();
  MotionTunables tun = test::shipped_face().tunables();
  const ShapeSchedule s = rough_schedule(&t, 0.4, 1.0, 1.0, tun);
  for (std::size_t i = 1; i < s.shapes.size(); ++i) CHECK(s.shapes[i].start == s.shapes[i - 1].end);
  for (const Shape& sh : s.shapes) {
    if (sh.endless()) continue;
    const VisemeSegment* v = t.viseme_segment_at(ms(sh.sound_start * 1000 + 0.01));
    if (!v) continue;  // the rest after the end
    CHECK(sh.sound_start == Approx(static_cast<double>(v->start) / kRate));
    CHECK(sh.sound_end == Approx(static_cast<double>(v->end()) / kRate));
    CHECK(sh.start == Approx(sh.sound_start - tun.anticipation).margin(tun.min_shape));
  }
  tun.anticipation = 0;
  // A 30 ms d between two long vowels is lengthened to the minimum, from both sides.
  const auto short_d = make_timeline({{"a", Viseme::aa, 200}, {"ɾ", Viseme::DD, 30}, {"ə", Viseme::E, 200}});
  const ShapeSchedule s2 = rough_schedule(&short_d, 0.2, 1.0, 1.0, tun);
  const Shape& d = s2.shapes[s2.index_at(0.215)];
  CHECK(d.viseme == Viseme::DD);
  CHECK(d.duration() == Approx(tun.min_shape));
  CHECK(d.start == Approx(0.200 - 0.020).margin(1e-4));
}

TEST_CASE("the face is at rest before the first phoneme, after the last, and with no utterance") {
  const auto t = patent_example(1000);  // one second of nothing before the first phoneme
  const Pose& rest = test::shipped_face().rest();
  for (auto name : kMotionModelNames) {
    INFO(name);
    const auto model = make_motion_model(name, test::shipped_face());
    CHECK(model->evaluate(nullptr, 0) == rest);
    CHECK(model->evaluate(nullptr, ms(250)) == rest);
    for (double when : {-50.0, 0.0, 300.0, 500.0}) CHECK(at(*model, t, when).distance(rest) < 1e-12);
    for (double when : {1404.0 + 700, 1404.0 + 5000}) CHECK(at(*model, t, when).distance(rest) < 1e-12);
    CHECK(at(*model, t, 1200).distance(rest) > 0.05);  // and not while speaking
    const UtteranceTimeline empty(2, kRate);
    CHECK(model->evaluate(&empty, ms(30)) == rest);
  }
}

TEST_CASE("coarticulation: long vowels reach their targets, neighbours colour short sounds") {
  const auto t = espeak_like();
  const FaceModel& face = test::shipped_face();
  const auto co = make_motion_model("coarticulation", face);
  // Centre of the 140 ms ɑː between t and p (190..330 ms, shown 20 ms early): open, with the
  // undershoot coarticulation gives; a long vowel reaches its target.
  CHECK(at(*co, t, 240)[PoseParam::jaw] > 0.65);
  const auto long_vowel = make_timeline({{"p", Viseme::PP, 80, 60, Viseme::aa}, {"ɑː", Viseme::aa, 300},
                                         {"p", Viseme::PP, 80, 60, Viseme::sil}});
  CHECK(at(*co, long_vowel, 210)[PoseParam::jaw] > 0.9);  // its centre after the rules
  // Openings at their centres: aa opens more than ih, and more than the 40 ms p closure
  // after it, which keeps some of the open vowel's jaw (the lips shut all the same).
  const double jaw_aa = at(*co, t, 240)[PoseParam::jaw];
  const double jaw_ih = at(*co, t, 410)[PoseParam::jaw];  // ih from p's release (370) to t (470)
  const double jaw_pp = at(*co, t, 330)[PoseParam::jaw];  // p's closure 330..370, shown 20 ms early
  CHECK(jaw_aa > jaw_ih);
  CHECK(jaw_aa > jaw_pp + 0.3);
  CHECK(at(*co, t, 350)[PoseParam::lip_closure] >= 1 - 1e-9);
  // Inside the long final pause the face settles to rest.
  CHECK(at(*co, t, 1200).distance(face.rest()) < 1e-12);
  // Continuous: no jump above what a fast lip move makes in 1 ms, except where a hard rule eases.
  double largest = 0;
  Pose previous = at(*co, t, 0);
  for (double when = 1; when < 1400; when += 1) {
    const Pose p = at(*co, t, when);
    largest = std::max(largest, p.distance(previous));
    previous = p;
  }
  CHECK(largest < 0.2);
}

TEST_CASE("timeline chunks: a pose never depends on chunks far beyond its neighbourhood") {
  // Evaluating on a timeline that is still growing gives, once the neighbourhood has arrived,
  // the same pose as on the finished timeline.
  const auto whole = espeak_like();
  UtteranceTimeline growing(3, kRate);
  TimelineChunk c = whole.as_chunk();
  TimelineChunk first, second;
  first.begin = 0;
  first.end = whole.phonemes()[8].start;
  second.begin = first.end;
  second.end = c.end;
  second.final = true;
  for (std::size_t i = 0; i < c.phonemes.size(); ++i) (i < 8 ? first : second).phonemes.push_back(c.phonemes[i]);
  for (const auto& v : c.visemes) (v.phoneme < 8 ? first : second).visemes.push_back(v);
  growing.append(first);
  for (auto name : kMotionModelNames) {
    INFO(name);
    const auto model = make_motion_model(name, test::shipped_face());
    for (double when : {100.0, 250.0, 330.0})  // far before the chunk boundary (710 ms)
      CHECK(at(*model, growing, when) == at(*model, whole, when));
  }
}

TEST_CASE("evaluation cost per frame stays small and flat on a long utterance") {
  const Unit cycle[] = {{"p", Viseme::PP, 70}, {"a", Viseme::aa, 120}, {"s", Viseme::SS, 90}, {"t", Viseme::DD, 40},
                        {"u", Viseme::ou, 110}, {"f", Viseme::FF, 80}, {"", Viseme::sil, 150}, {"i", Viseme::ih, 90}};
  const auto timeline_of = [&](int phonemes) {
    std::vector<Unit> units;
    for (int i = 0; i < phonemes; ++i) units.push_back(cycle[i % 8]);
    return make_timeline(units);
  };
  const auto long_one = timeline_of(2500);   // about 3.7 minutes
  const auto hour = timeline_of(40000);      // about an hour
  const auto short_one = timeline_of(64);    // about 6 s
  for (auto name : kMotionModelNames) {
    const auto model = make_motion_model(name, test::shipped_face());
    // Microseconds per evaluation over `frames` instants spread over the whole of `t`.
    double sink = 0;
    const auto time_per_evaluation = [&](const UtteranceTimeline& t, int frames) {
      const double length_s = static_cast<double>(t.covered_end()) / kRate;
      const auto begin = std::chrono::steady_clock::now();
      for (int i = 0; i < frames; ++i) sink += model->evaluate_at(&t, length_s * i / frames)[PoseParam::jaw];
      return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - begin).count() / frames;
    };
    // Small: the time of one evaluation on the long utterance.
    const double us = time_per_evaluation(long_one, 20000);
    std::cout << "motion model " << name << ": " << us << " us per evaluation (" << sink << ")\n";
    CHECK(test::below("motion model " + std::string(name) + ": time per evaluation, 3.7 min timeline", us, 500, "us"));
    // Flat: hardly dearer on an hour's utterance than on 6 s of it. Anything that grows with
    // the utterance (a scan from its start, work per phoneme: 80,000 segments against 128)
    // would make it many times dearer; bisections cost log2(n), about twice as much here.
    // Rounds of both alternate and the quickest round of each counts, so that a busy machine
    // slows both alike.
    double hour_us = 1e300, short_us = 1e300;
    for (int round = 0; round < 10; ++round) {
      short_us = std::min(short_us, time_per_evaluation(short_one, 2000));
      hour_us = std::min(hour_us, time_per_evaluation(hour, 2000));
    }
    CHECK(test::below("motion model " + std::string(name) + ": time per evaluation, 1 h over 6 s timeline",
                      hour_us / short_us, 6, "times"));
  }
}

TEST_CASE("coarticulation: no kink in the lips where a pause begins (the end of \"cheese\")") {
  // iː z, then the pause: the rest floor takes over from where the pause's shape starts.
  const auto t = make_timeline({{"iː", Viseme::ih, 200}, {"z", Viseme::SS, 100}, {"", Viseme::sil, 400}});
  const auto co = make_motion_model("coarticulation", test::shipped_face());
  const auto spread = [&](double when_ms) { return co->evaluate_at(&t, when_ms / 1000)[PoseParam::spread]; };
  // The largest change of slope (per ms, over 0.5 ms steps) from 40 ms before to 60 ms after
  // the pause's shape starts (300 ms, shown 20 ms early).
  double largest = 0, at = 0;
  const double h = 0.5;
  for (double when = 240; when < 340; when += h) {
    const double bend = std::abs(spread(when + h) - 2 * spread(when) + spread(when - h)) / h;
    if (bend > largest) largest = bend, at = when;
  }
  INFO("largest change of the spread's slope: " << largest << " per ms, at " << at << " ms");
  CHECK(largest < 0.004);
}
