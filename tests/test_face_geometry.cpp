// The face's outlines as geometry, without pixels: the mouth, the eyes, the brows and the
// head as pure functions of a pose and the face's look.
// ctest-labels: unit;display
// ctest-link: avspeech_face_render
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "client/display/brow_geometry.hpp"
#include "client/display/eye_geometry.hpp"
#include "client/display/head_geometry.hpp"
#include "client/display/mouth_geometry.hpp"
#include "tests/support/shipped_look.hpp"

using namespace avspeech::display;
using avspeech::animation::Pose;
using avspeech::animation::PoseParam;
using avspeech::test::shipped_look;

namespace {

constexpr double kTol = 1e-12;

Pose pose_of(std::initializer_list<std::pair<PoseParam, double>> values) {
  Pose p;
  for (const auto& [param, v] : values) p[param] = v;
  return p;
}

// Viseme poses as the shipped face file has them (data/faces/default.json).
const Pose kPP = pose_of({{PoseParam::protrusion, 0.1}, {PoseParam::lip_closure, 1.0}});
const Pose kFF = pose_of({{PoseParam::jaw, 0.08}, {PoseParam::spread, 0.2}, {PoseParam::upper_lip_raise, 0.3},
                          {PoseParam::lower_lip_tuck, 1.0}, {PoseParam::teeth, 0.8}});
const Pose kAA = pose_of({{PoseParam::jaw, 1.0}, {PoseParam::spread, 0.1}, {PoseParam::upper_lip_raise, 0.3},
                          {PoseParam::teeth, 0.6}, {PoseParam::tongue, 0.2}});
const Pose kTH = pose_of({{PoseParam::jaw, 0.25}, {PoseParam::spread, 0.1}, {PoseParam::upper_lip_raise, 0.2},
                          {PoseParam::teeth, 0.9}, {PoseParam::tongue, 0.6}});

std::vector<Pose> random_poses(int count) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> u01(0, 1), u11(-1, 1);
  std::vector<Pose> poses;
  for (int k = 0; k < count; ++k) {
    Pose p;
    for (const auto param : avspeech::animation::all_params())
      p[param] = avspeech::animation::param_min(param) < 0 ? u11(random) : u01(random);
    poses.push_back(p);
  }
  return poses;
}

std::size_t middle(const Contour& c) { return c.size() / 2; }

// The inner edges' distance at the middle of the mouth.
double opening_at_middle(const MouthOutlines& m) {
  const auto i = middle(m.upper_lip.b);
  return m.lower_lip.a[i].y - m.upper_lip.b[i].y;
}
double width(const Contour& c) { return c.back().x - c.front().x; }

// Area of the polygon a[0..n-1], b[n-1..0].
double area(const Strip& s) {
  Contour poly = s.a;
  poly.insert(poly.end(), s.b.rbegin(), s.b.rend());
  double twice = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const FPoint& p = poly[i];
    const FPoint& q = poly[(i + 1) % poly.size()];
    twice += p.x * q.y - q.x * p.y;
  }
  return std::abs(twice) / 2;
}

// Whether `c` is its own mirror image across x = 0, read backwards.
bool mirrored(const Contour& c) {
  for (std::size_t i = 0, n = c.size(); i < n; ++i)
    if (std::abs(c[i].x + c[n - 1 - i].x) > kTol || std::abs(c[i].y - c[n - 1 - i].y) > kTol) return false;
  return true;
}
bool mirrored(const Strip& s) { return mirrored(s.a) && mirrored(s.b); }
// Whether `b` is `a`'s mirror image across x = 0 (point for point, or read backwards).
bool mirror_images(const Contour& a, const Contour& b, bool backwards) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0, n = a.size(); i < n; ++i) {
    const FPoint& q = b[backwards ? n - 1 - i : i];
    if (std::abs(a[i].x + q.x) > kTol || std::abs(a[i].y - q.y) > kTol) return false;
  }
  return true;
}

}  // namespace

// ---- the mouth ----

TEST_CASE("mouth: closed lips for PP, the upper lip's lower edge on the lower lip's upper edge") {
  const FaceLook& look = shipped_look();
  const MouthOutlines m = mouth_outlines(kPP, look);
  CHECK_FALSE(m.opening);
  REQUIRE(m.upper_lip.b.size() == m.lower_lip.a.size());
  for (std::size_t i = 0; i < m.upper_lip.b.size(); ++i) {
    CHECK(m.upper_lip.b[i].x == m.lower_lip.a[i].x);
    CHECK(std::abs(m.upper_lip.b[i].y - m.lower_lip.a[i].y) < kTol);
  }
  CHECK(m.lip_line);  // drawn where they meet
  CHECK_FALSE(m.tongue);
  CHECK_FALSE(m.upper_teeth);
  CHECK_FALSE(m.lower_teeth);
  // aa is open, with the opening between the same edges
  const MouthOutlines open = mouth_outlines(kAA, look);
  REQUIRE(open.opening);
  CHECK(open.opening->a == open.upper_lip.b);
  CHECK(open.opening->b == open.lower_lip.a);
  CHECK_FALSE(open.lip_line);
}

TEST_CASE("mouth: the opening grows with the jaw, up to max_opening") {
  const FaceLook& look = shipped_look();
  double previous_gap = -1, previous_area = -1;
  for (double jaw = 0; jaw <= 1.0001; jaw += 0.1) {
    const MouthOutlines m = mouth_outlines(pose_of({{PoseParam::jaw, jaw}}), look);
    const double gap = opening_at_middle(m);
    const double a = m.opening ? area(*m.opening) : 0;
    INFO("jaw " << jaw << ": gap " << gap << ", area " << a);
    CHECK(gap > previous_gap);
    CHECK(a > previous_area);
    previous_gap = gap;
    previous_area = a;
  }
  CHECK(previous_gap == Approx(look.max_opening));
  // the upper lip moves upper_lip_opening_share of it, the jaw carries the lower lip the rest
  const MouthOutlines wide = mouth_outlines(pose_of({{PoseParam::jaw, 1}}), look);
  const auto i = middle(wide.upper_lip.b);
  CHECK(look.mouth_y - wide.upper_lip.b[i].y == Approx(look.upper_lip_opening_share * look.max_opening));
  // and lip_closure seals it whatever the jaw does
  CHECK(opening_at_middle(mouth_outlines(pose_of({{PoseParam::jaw, 1}, {PoseParam::lip_closure, 1}}), look)) ==
        Approx(0).margin(kTol));
}

TEST_CASE("mouth: rounding and protrusion narrow it, spreading widens it") {
  const FaceLook& look = shipped_look();
  const MouthOutlines rest = mouth_outlines(pose_of({{PoseParam::jaw, 0.4}}), look);
  const MouthOutlines round = mouth_outlines(pose_of({{PoseParam::jaw, 0.4}, {PoseParam::spread, -1}}), look);
  const MouthOutlines pushed = mouth_outlines(pose_of({{PoseParam::jaw, 0.4}, {PoseParam::protrusion, 1}}), look);
  const MouthOutlines spread = mouth_outlines(pose_of({{PoseParam::jaw, 0.4}, {PoseParam::spread, 1}}), look);
  CHECK(width(round.upper_lip.a) < width(rest.upper_lip.a));
  CHECK(width(pushed.upper_lip.a) < width(rest.upper_lip.a));
  CHECK(width(spread.upper_lip.a) > width(rest.upper_lip.a));
  // the opening narrows more than the mouth: rounded lips gather round a smaller hole
  CHECK(width(round.opening->a) / width(round.upper_lip.a) < width(rest.opening->a) / width(rest.upper_lip.a));
  CHECK(width(round.opening->a) < width(rest.opening->a));
  // the sizes the face file names
  const double jaw_factor = 1 - look.mouth_jaw_narrowing * 0.4;
  CHECK(width(rest.upper_lip.a) == Approx(look.mouth_width * jaw_factor));
  CHECK(width(spread.upper_lip.a) == Approx(look.mouth_width * (1 + look.mouth_spread_widening) * jaw_factor));
  CHECK(width(round.upper_lip.a) == Approx(look.mouth_width * (1 - look.mouth_rounding_narrowing) * jaw_factor));
  // protruded lips keep a small hole with the jaw closed
  CHECK(opening_at_middle(mouth_outlines(pose_of({{PoseParam::protrusion, 1}}), look)) ==
        Approx(look.protruded_opening * look.max_opening));
}

TEST_CASE("mouth: every part is symmetric about the face's axis, but the sheen") {
  const FaceLook& look = shipped_look();
  std::vector<Pose> poses = random_poses(40);
  poses.insert(poses.end(), {kPP, kFF, kAA, kTH});
  for (const Pose& random : poses) {
    const MouthOutlines m = mouth_outlines(random.clamped(), look);
    CHECK(mirrored(m.upper_lip));
    CHECK(mirrored(m.lower_lip));
    if (m.opening) CHECK(mirrored(*m.opening));
    if (m.tongue) CHECK(mirrored(*m.tongue));
    if (m.tongue_tip) CHECK(mirrored(*m.tongue_tip));
    if (m.upper_teeth) CHECK(mirrored(*m.upper_teeth));
    if (m.lower_teeth) CHECK(mirrored(*m.lower_teeth));
    if (m.lip_line) CHECK(mirrored(m.lip_line->points));
    if (!m.creases.empty()) {
      REQUIRE(m.creases.size() == 2);
      CHECK(mirror_images(m.creases[0].points, m.creases[1].points, false));
      CHECK(m.creases[0].half_widths == m.creases[1].half_widths);
    }
  }
}

TEST_CASE("mouth: the lips lie above and below the opening, never crossed") {
  const FaceLook& look = shipped_look();
  for (const Pose& random : random_poses(200)) {
    const MouthOutlines m = mouth_outlines(random.clamped(), look);
    for (std::size_t i = 0; i < m.upper_lip.a.size(); ++i) {
      CHECK(m.upper_lip.a[i].y <= m.upper_lip.b[i].y + kTol);  // outer edge above the inner one
      CHECK(m.upper_lip.b[i].y <= m.lower_lip.a[i].y + kTol);  // the opening, or the lips touch
      CHECK(m.lower_lip.a[i].y <= m.lower_lip.b[i].y + kTol);
    }
    // the corners: both lips end in the same two points
    CHECK(m.upper_lip.a.front() == m.lower_lip.b.front());
    CHECK(m.upper_lip.b.front() == m.lower_lip.a.front());
  }
}

TEST_CASE("mouth: a tuck puts the lower lip behind the upper teeth (f, v)") {
  const FaceLook& look = shipped_look();
  const MouthOutlines ff = mouth_outlines(kFF, look);
  REQUIRE(ff.upper_teeth);
  const auto i = middle(ff.upper_teeth->b);
  const double teeth_end = ff.upper_teeth->b[i].y;
  const double lip_top = ff.lower_lip.a[middle(ff.lower_lip.a)].y;
  // the lower lip's upper edge lies up under the teeth, which (painted after it) cover it
  CHECK(teeth_end > lip_top);
  CHECK(lip_top - ff.upper_lip.b[middle(ff.upper_lip.b)].y ==
        Approx(look.tooth_height * look.tucked_lip_height));
  CHECK_FALSE(ff.lower_teeth);  // hidden by the tucked lip
  // untucked, the same teeth end at the lower lip
  Pose untucked = kFF;
  untucked[PoseParam::lower_lip_tuck] = 0;
  const MouthOutlines open = mouth_outlines(untucked, look);
  REQUIRE(open.upper_teeth);
  CHECK(open.upper_teeth->b[middle(open.upper_teeth->b)].y <= open.lower_lip.a[middle(open.lower_lip.a)].y + kTol);
}

TEST_CASE("mouth: a smile lifts the corners and creases beyond them, a frown lowers them") {
  const FaceLook& look = shipped_look();
  const double rest = mouth_outlines(Pose{}, look).upper_lip.a.front().y;
  const MouthOutlines smile = mouth_outlines(pose_of({{PoseParam::mouth_corners, 1}}), look);
  const MouthOutlines frown = mouth_outlines(pose_of({{PoseParam::mouth_corners, -1}}), look);
  CHECK(smile.upper_lip.a.front().y == Approx(rest - look.corner_range));
  CHECK(frown.upper_lip.a.front().y == Approx(rest + look.corner_range));
  REQUIRE(smile.creases.size() == 2);
  REQUIRE(frown.creases.size() == 2);
  // a smile's crease runs up from the corner, a frown's down
  CHECK(smile.creases[0].points.back().y < smile.creases[0].points.front().y);
  CHECK(frown.creases[0].points.back().y > frown.creases[0].points.front().y);
  CHECK(mouth_outlines(pose_of({{PoseParam::mouth_corners, 0.1}}), look).creases.empty());
}

TEST_CASE("mouth: teeth and tongue only where the pose shows them") {
  const FaceLook& look = shipped_look();
  Pose bare = kAA;
  bare[PoseParam::teeth] = 0;
  bare[PoseParam::tongue] = 0;
  const MouthOutlines m = mouth_outlines(bare, look);
  CHECK_FALSE(m.upper_teeth);
  CHECK_FALSE(m.lower_teeth);
  CHECK_FALSE(m.tongue);
  CHECK_FALSE(m.tongue_tip);
  const MouthOutlines th = mouth_outlines(kTH, look);
  CHECK(th.upper_teeth);
  CHECK(th.lower_teeth);
  CHECK(th.tongue);
  CHECK(th.tongue_tip);  // tongue 0.6: the tip between the teeth
  CHECK_FALSE(mouth_outlines(kAA, look).tongue_tip);  // tongue 0.2 lies low
}

TEST_CASE("mouth: the face file's coefficients shape it") {
  FaceLook stiff = shipped_look();
  stiff.mouth_spread_widening = 0;
  const Pose spread = pose_of({{PoseParam::spread, 1}});
  CHECK(width(mouth_outlines(spread, stiff).upper_lip.a) == Approx(stiff.mouth_width));
  FaceLook level = shipped_look();
  level.upper_lip_opening_share = 0;  // the jaw carries the whole opening
  const MouthOutlines m = mouth_outlines(pose_of({{PoseParam::jaw, 1}}), level);
  CHECK(m.upper_lip.b[middle(m.upper_lip.b)].y == Approx(level.mouth_y));
}

// ---- eyes and brows ----

TEST_CASE("eyes: the lid covers lid_rest of the eye when open and closes onto the bottom when blinking") {
  const FaceLook& look = shipped_look();
  const EyeOutlines open = eye_outlines(Pose{}, look, Side::right);
  const EyeOutlines shut = eye_outlines(pose_of({{PoseParam::blink, 1}}), look, Side::right);
  const auto i = middle(open.white.a);
  const double top = open.white.a[i].y, bottom = open.white.b[i].y;
  CHECK((open.upper_lid.b[i].y - top) / (bottom - top) == Approx(look.lid_rest).margin(0.01));
  for (std::size_t k = 0; k < shut.upper_lid.b.size(); ++k) CHECK(shut.upper_lid.b[k].y >= shut.white.b[k].y);
  // the lashes follow the lid's edge
  CHECK(shut.lashes.points[middle(shut.lashes.points)].y > open.lashes.points[middle(open.lashes.points)].y);
}

TEST_CASE("eyes: mirror images of each other, outer corners up, iris inside") {
  const FaceLook& look = shipped_look();
  for (const Pose& pose : random_poses(10)) {
    const EyeOutlines l = eye_outlines(pose.clamped(), look, Side::left);
    const EyeOutlines r = eye_outlines(pose.clamped(), look, Side::right);
    CHECK(mirror_images(l.white.a, r.white.a, true));
    CHECK(mirror_images(l.white.b, r.white.b, true));
    CHECK(mirror_images(l.upper_lid.b, r.upper_lid.b, true));
    // (the crease is the one exception: on both eyes it runs a sample further to the right)
    for (const EyeOutlines* e : {&l, &r})
      for (std::size_t k = 0; k < e->crease.points.size(); ++k) CHECK(e->crease.points[k].y < e->white.a[k + 4].y);
    CHECK(mirror_images(l.lower_lid.points, r.lower_lid.points, true));
    CHECK(mirror_images(l.lashes.points, r.lashes.points, true));
    // Both irises turn the same way with the gaze: mirrored, the gaze turned the other way.
    Pose mirrored = pose.clamped();
    mirrored[PoseParam::gaze_yaw] = -mirrored[PoseParam::gaze_yaw];
    CHECK(l.iris.centre.x == Approx(-eye_outlines(mirrored, look, Side::right).iris.centre.x));
  }
  const EyeOutlines r = eye_outlines(Pose{}, look, Side::right);
  const double outer = r.white.a.back().y, inner = r.white.a.front().y;  // x grows outwards on the right
  CHECK(inner - outer == Approx(2 * look.eye_tilt));
  const auto i = middle(r.white.a);
  CHECK(r.iris.centre.y > r.white.a[i].y);
  CHECK(r.iris.centre.y < r.white.b[i].y);
}

TEST_CASE("brows: raised higher, lowered lower, furrowed down and in at the inner end; mirrored") {
  const FaceLook& look = shipped_look();
  const Stroke rest = brow_outline(Pose{}, look, Side::right);
  const Stroke up = brow_outline(pose_of({{PoseParam::brow_raise, 1}}), look, Side::right);
  const Stroke down = brow_outline(pose_of({{PoseParam::brow_raise, -1}}), look, Side::right);
  const Stroke furrow = brow_outline(pose_of({{PoseParam::brow_furrow, 1}}), look, Side::right);
  for (std::size_t i = 0; i < rest.points.size(); ++i) {
    CHECK(up.points[i].y < rest.points[i].y);
    CHECK(down.points[i].y > rest.points[i].y);
  }
  CHECK(furrow.points.front().y == Approx(rest.points.front().y + look.brow_furrow_range));
  CHECK(furrow.points.front().x == Approx(rest.points.front().x - look.brow_furrow_pull));  // towards the nose
  CHECK(furrow.points.back().y == Approx(rest.points.back().y));  // the outer end stays
  const Stroke left = brow_outline(pose_of({{PoseParam::brow_furrow, 0.5}, {PoseParam::brow_raise, 0.3}}), look, Side::left);
  const Stroke right = brow_outline(pose_of({{PoseParam::brow_furrow, 0.5}, {PoseParam::brow_raise, 0.3}}), look, Side::right);
  CHECK(mirror_images(left.points, right.points, false));
}

// ---- the head ----

TEST_CASE("head: the chin follows the jaw; the chin's shadow clears the hair and ears of the default face") {
  const FaceLook& look = shipped_look();
  auto lowest = [](const Strip& s) {
    double y = -1e9;
    for (const auto& p : s.a) y = std::max(y, p.y);
    return y;
  };
  const double closed = lowest(head_outlines(Pose{}, look).outline);
  const double open = lowest(head_outlines(pose_of({{PoseParam::jaw, 1}}), look).outline);
  CHECK(open - closed == Approx(look.chin_drop));
  CHECK(chin_shadow(pose_of({{PoseParam::jaw, 1}}), look).centre.y -
            chin_shadow(Pose{}, look).centre.y == Approx(look.chin_drop));
  CHECK(mirror_images(head_outlines(Pose{}, look).outline.a, head_outlines(Pose{}, look).outline.b, false));
  CHECK(chin_shadow_clear_of_hair(look, 0.001));
  FaceLook long_ears = look;
  long_ears.ear_half_height = 0.4;
  CHECK_FALSE(chin_shadow_clear_of_hair(long_ears, 0.001));
}
