// The photo face (data/faces/photo.json, a NASA portrait): its mesh never folds over the
// whole range of poses the motion models can give, the picture comes back pixel for pixel
// at the pose it shows, the face at rest equals the picture outside the mouth, eyes and brows,
// closed lips show no inside of the mouth (over the teeth the picture shows), open ones do,
// and closed eyes are closed.
// ctest-labels: unit;display
// ctest-link: avspeech_face_paint
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "client/display/face_painter.hpp"
#include "client/display/photo_face_painter.hpp"
#include "client/display/texture_raster.hpp"
#include "common/animation/face_model.hpp"

using namespace avspeech;
using animation::Pose;
using animation::PoseParam;
using display::FPoint;

namespace {

const animation::FaceModel& photo_face() {
  static const animation::FaceModel face =
      animation::FaceModel::load(animation::FaceModel::find("photo", AVSPEECH_SOURCE_DATA_DIR), AVSPEECH_SOURCE_DATA_DIR);
  return face;
}

const display::FaceLook& photo_look() {
  static const display::FaceLook look = display::look_of(photo_face());
  return look;
}

struct Frame {
  int width, height;
  std::vector<std::uint8_t> pixels;
  display::Canvas canvas() { return {pixels.data(), width * 4, width, height}; }
  const std::uint8_t* at(int x, int y) const { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * 4; }
};

Frame painted(display::FacePainter& painter, const Pose& pose, int width, int height) {
  Frame f{width, height, std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height * 4)};
  painter.paint(f.canvas(), pose);
  return f;
}

Pose viseme(Viseme v) { return photo_face().viseme_pose(v); }

// Pixels of the picture's size whose colour is the mouth's inside (cavity), within `tolerance`.
long cavity_pixels(const Frame& f, display::Rgba cavity, int tolerance = 6) {
  long n = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const std::uint8_t* p = f.at(x, y);
      if (std::abs(p[0] - cavity.r) <= tolerance && std::abs(p[1] - cavity.g) <= tolerance && std::abs(p[2] - cavity.b) <= tolerance) ++n;
    }
  return n;
}

}  // namespace

TEST_CASE("the photo face's mesh folds at no pose of the parameter grid, nor at random poses of every parameter") {
  const display::PhotoWarp warp(*photo_look().photo, photo_look(), 256, 256);
  const display::PhotoMesh& mesh = warp.mesh();
  REQUIRE(mesh.triangles.size() > 100);
  REQUIRE(std::count(mesh.in_mouth.begin(), mesh.in_mouth.end(), true) > 4);
  for (const auto& t : mesh.triangles)
    REQUIRE(display::doubled_area(mesh.points[t[0]].at, mesh.points[t[1]].at, mesh.points[t[2]].at) > 0);
  // Every parameter that moves the mesh, at its ends and middle: 3^10 poses.
  const PoseParam moving[] = {PoseParam::jaw,        PoseParam::spread,   PoseParam::protrusion,    PoseParam::lip_closure,
                              PoseParam::mouth_corners, PoseParam::upper_lip_raise, PoseParam::blink, PoseParam::brow_raise,
                              PoseParam::head_yaw,   PoseParam::head_pitch};
  constexpr int kParams = sizeof moving / sizeof moving[0];
  display::PhotoPose placed;
  long poses = 0, inverted = 0;
  double smallest = 1e300;
  for (int code = 0; code < 59049; ++code) {  // 3^10
    Pose pose;
    int c = code;
    for (int k = 0; k < kParams; ++k, c /= 3) {
      const double low = animation::param_min(moving[k]);
      pose[moving[k]] = low + (1 - low) * (c % 3) / 2.0;
    }
    warp.place(pose, placed);
    ++poses;
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      const auto& t = mesh.triangles[i];
      const double area = display::doubled_area(placed.points[t[0]], placed.points[t[1]], placed.points[t[2]]);
      // The mouth's inside and the eyes close to nothing: they may reach zero, never below.
      if (area < -1e-9) {
        if (inverted++ < 5) {
          std::printf("inverted triangle %zu (%s) at pose", i, mesh.in_mouth[i] ? "mouth" : "skin");
          for (int k = 0; k < kParams; ++k) std::printf(" %s=%g", std::string(animation::param_name(moving[k])).c_str(), pose[moving[k]]);
          std::printf("\n");
          for (int v : t)
            std::printf("   point %d role %d contour %d sample %g at (%.2f %.2f) -> (%.2f %.2f)\n", v,
                        static_cast<int>(mesh.points[v].role), mesh.points[v].contour, mesh.points[v].sample,
                        mesh.points[v].at.x, mesh.points[v].at.y, placed.points[v].x, placed.points[v].y);
        }
      }
      if (!mesh.in_mouth[i]) smallest = std::min(smallest, area);
    }
  }
  // Then every parameter at once, anywhere in its range (a fixed seed: the same poses each run).
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  const auto uniform = [&] {
    state ^= state << 13, state ^= state >> 7, state ^= state << 17;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int n = 0; n < 20000; ++n) {
    Pose pose;
    for (const PoseParam p : animation::all_params()) {
      const double low = animation::param_min(p);
      pose[p] = low + (1 - low) * uniform();
    }
    warp.place(pose, placed);
    ++poses;
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      const auto& t = mesh.triangles[i];
      if (display::doubled_area(placed.points[t[0]], placed.points[t[1]], placed.points[t[2]]) < -1e-9 && inverted++ < 5)
        std::printf("inverted triangle %zu at a random pose\n", i);
    }
  }
  std::printf("%ld poses, %zu triangles each: %ld inverted; smallest doubled area outside the mouth %.4f px^2\n", poses,
              mesh.triangles.size(), inverted, smallest);
  CHECK(inverted == 0);
}

TEST_CASE("at the pose it shows, the picture comes back pixel for pixel; at rest it is unchanged outside the features") {
  display::FacePainter painter(photo_look());
  const display::RgbaImage picture = display::load_image(photo_look().photo->image_file);
  REQUIRE(picture.width == 256);
  const Frame same = painted(painter, photo_look().photo->pose, picture.width, picture.height);
  long differing = 0;
  for (std::size_t i = 0; i < same.pixels.size(); ++i) differing += same.pixels[i] != picture.pixels[i];
  CHECK(differing == 0);

  // At rest (the lips closed, as the picture's are not): outside the boxes of the mouth, the
  // eyes and the brows (with a margin of 6 pixels), the mean difference in grey levels.
  const Frame rest = painted(painter, viseme(Viseme::sil), picture.width, picture.height);
  const auto& photo = *photo_look().photo;
  std::vector<display::PixelBox> features;
  const auto box_of = [&](std::initializer_list<const display::Contour*> contours) {
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const auto* c : contours)
      for (const FPoint p : *c) x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    features.push_back({static_cast<int>(x0) - 6, static_cast<int>(y0) - 6, static_cast<int>(x1) + 7, static_cast<int>(y1) + 7});
  };
  box_of({&photo.lips_upper_outer, &photo.lips_lower_outer});
  for (int s = 0; s < 2; ++s) box_of({&photo.eye_upper[s], &photo.eye_lower[s], &photo.brow[s]});
  double difference = 0;
  long counted = 0, changed_outside = 0;
  for (int y = 0; y < picture.height; ++y)
    for (int x = 0; x < picture.width; ++x) {
      bool in_feature = false;
      for (const auto& b : features) in_feature |= x >= b.x0 && x < b.x1 && y >= b.y0 && y < b.y1;
      if (in_feature) continue;
      const std::uint8_t *a = rest.at(x, y), *b = picture.at(x, y);
      const double grey = (std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2])) / 3.0;
      difference += grey;
      changed_outside += grey > 0;
      ++counted;
    }
  std::printf("at rest: mean difference %.3f grey levels over %ld pixels outside the features (%ld differ)\n",
              difference / counted, counted, changed_outside);
  CHECK(difference / counted < 2.0);
}

TEST_CASE("the photo face's lips close over the picture's teeth for p, b, m, and open for vowels") {
  // The mouth's inside in a colour that nothing else has, so that each of its pixels is seen.
  display::FaceLook look = photo_look();
  look.cavity = {0, 255, 0, 255};
  display::FacePainter painter(look);
  const display::Rgba cavity = look.cavity;
  CHECK(cavity_pixels(painted(painter, photo_look().photo->pose, 256, 256), cavity) == 0);
  const long open = cavity_pixels(painted(painter, viseme(Viseme::aa), 256, 256), cavity);
  std::printf("cavity pixels: aa %ld", open);
  CHECK(open > 40);
  for (const Viseme v : {Viseme::PP}) {
    const long closed = cavity_pixels(painted(painter, viseme(v), 256, 256), cavity);
    std::printf(", PP %ld\n", closed);
    CHECK(closed == 0);
  }
  // And with the head turned as far as it goes, at 640x480.
  Pose turned = viseme(Viseme::PP);
  turned[PoseParam::head_yaw] = 1;
  turned[PoseParam::head_pitch] = -1;
  CHECK(cavity_pixels(painted(painter, turned, 640, 480), cavity) == 0);
}

TEST_CASE("closed eyes are closed: each upper lid lies on its lower one") {
  const display::PhotoWarp warp(*photo_look().photo, photo_look(), 256, 256);
  Pose closed;
  closed[PoseParam::blink] = 1;
  display::PhotoPose placed;
  warp.place(closed, placed);
  const display::PhotoMesh& mesh = warp.mesh();
  int lid_points = 0;
  for (std::size_t k = 0; k < mesh.points.size(); ++k) {
    const display::MeshPoint& p = mesh.points[k];
    if (p.role != display::PointRole::lid || p.contour % 2 != 0) continue;  // the upper lids' points
    // its lower lid's point at the same sample
    for (std::size_t j = 0; j < mesh.points.size(); ++j) {
      const display::MeshPoint& q = mesh.points[j];
      if (q.role == display::PointRole::lid && q.contour == p.contour + 1 && q.sample == p.sample) {
        CHECK(std::hypot(placed.points[k].x - placed.points[j].x, placed.points[k].y - placed.points[j].y) < 1e-9);
        ++lid_points;
      }
    }
  }
  CHECK(lid_points == 2 * (display::kLidSamples - 2));
}


TEST_CASE("bad photo faces are refused with what is wrong, and a broken pose paints nothing") {
  const animation::PhotoParts good = *photo_face().photo();
  const auto refused = [](animation::PhotoParts parts) -> std::string {
    try {
      const display::PhotoLook look = display::photo_look_from(parts);
      const display::PhotoWarp warp(look, photo_look(), 256, 256);
      return "";
    } catch (const std::exception& e) {
      return e.what();
    }
  };
  CHECK(refused(good).empty());
  auto crossing = good;  // the inner upper lip dragged below the lower one
  crossing.landmarks["lips_upper_inner"][11] += 20;
  CHECK_THAT(refused(crossing), Catch::Contains("passes below"));
  auto not_a_number = good;
  not_a_number.landmarks["nose"][0] = std::nan("");
  CHECK_THAT(refused(not_a_number), Catch::Contains("not a number"));
  auto outside = good;
  outside.landmarks["nose"][0] = 1e6;
  CHECK_THAT(refused(outside), Catch::Contains("outside the picture"));
  auto one_eye = good;  // both eyes where the left one is
  one_eye.landmarks["eye_right_upper"] = good.landmarks.at("eye_left_upper");
  one_eye.landmarks["eye_right_lower"] = good.landmarks.at("eye_left_lower");
  CHECK_FALSE(refused(one_eye).empty());
  auto missing = good;
  missing.landmarks.erase("jaw");
  CHECK_THAT(refused(missing), Catch::Contains("no \"jaw\""));

  // Not a picture at all.
  const std::vector<std::uint8_t> garbage(100, 7);
  CHECK_THROWS_AS(display::decode_image(garbage), std::runtime_error);

  // A triangle with a vertex that is not a number, or far beyond any canvas: nothing painted.
  display::RgbaImage picture{2, 2, std::vector<std::uint8_t>(16, 200)};
  std::vector<std::uint8_t> pixels(64 * 64 * 4, 0);
  const display::Canvas canvas{pixels.data(), 64 * 4, 64, 64};
  const std::array<FPoint, 3> from{FPoint{0, 0}, FPoint{2, 0}, FPoint{0, 2}};
  CHECK(display::paint_textured_triangle(canvas, {FPoint{1, 1}, FPoint{std::nan(""), 5}, FPoint{1, 60}}, from, picture).empty());
  CHECK(display::paint_textured_triangle(canvas, {FPoint{1, 1}, FPoint{1e30, 5}, FPoint{1, 60}}, from, picture).empty());
  // A sliver thinner than the raster's grid paints no pixel, and a proper one paints.
  CHECK(std::count(pixels.begin(), pixels.end(), 200) == 0);
  display::paint_textured_triangle(canvas, {FPoint{1, 1}, FPoint{60, 1.0001}, FPoint{1, 1.0002}}, from, picture);
  CHECK(std::count(pixels.begin(), pixels.end(), 200) == 0);
  display::paint_textured_triangle(canvas, {FPoint{1, 1}, FPoint{60, 1}, FPoint{1, 60}}, from, picture);
  CHECK(std::count(pixels.begin(), pixels.end(), 200) > 1000);
}
