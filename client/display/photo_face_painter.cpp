#include "client/display/photo_face_painter.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "client/display/texture_raster.hpp"

namespace avspeech::display {
namespace {

// How far the mouth's inside is grown past the lips' inner edges, in the picture's pixels.
constexpr double kCavityGrowth = 0.6;

FPoint on_canvas(const Placement& place, FPoint p) { return {place.cx + p.x * place.scale, place.cy + p.y * place.scale}; }

}  // namespace

PhotoFacePainter::PhotoFacePainter(const FaceLook& look, std::shared_ptr<const RgbaImage> picture)
    : look_(look), picture_(std::move(picture)), warp_(*look.photo, look, picture_->width, picture_->height) {}

Placement PhotoFacePainter::placement(int width, int height) const {
  Placement p;
  p.scale = std::min(static_cast<double>(width) / picture_->width, static_cast<double>(height) / picture_->height);
  p.cx = (width - picture_->width * p.scale) / 2;
  p.cy = (height - picture_->height * p.scale) / 2;
  return p;
}

PixelBox PhotoFacePainter::paint_triangle(const Canvas& canvas, const Placement& place, const std::array<int, 3>& t,
                                          const std::array<FPoint, 3>& at) const {
  const PhotoMesh& mesh = warp_.mesh();
  return paint_textured_triangle(canvas, {on_canvas(place, at[0]), on_canvas(place, at[1]), on_canvas(place, at[2])},
                                 {mesh.points[t[0]].at, mesh.points[t[1]].at, mesh.points[t[2]].at}, *picture_);
}

void PhotoFacePainter::paint_unchanging(const Canvas& canvas, const Placement& place) {
  const std::size_t row_bytes = static_cast<std::size_t>(canvas.width) * 4;
  if (unchanging_.empty() || unchanging_width_ != canvas.width || unchanging_height_ != canvas.height) {
    raster_.set_target(canvas, place);
    raster_.fill(look_.background);
    const PhotoMesh& mesh = warp_.mesh();
    for (const auto& t : mesh.triangles) paint_triangle(canvas, place, t, {mesh.points[t[0]].at, mesh.points[t[1]].at, mesh.points[t[2]].at});
    unchanging_.resize(row_bytes * canvas.height);
    for (int y = 0; y < canvas.height; ++y)
      std::memcpy(unchanging_.data() + y * row_bytes, canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch, row_bytes);
    unchanging_width_ = canvas.width;
    unchanging_height_ = canvas.height;
    return;
  }
  const PixelBox box = last_moving_;
  for (int y = box.y0; y < box.y1; ++y)
    std::memcpy(canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch + static_cast<std::size_t>(box.x0) * 4,
                unchanging_.data() + y * row_bytes + static_cast<std::size_t>(box.x0) * 4,
                static_cast<std::size_t>(box.x1 - box.x0) * 4);
}

void PhotoFacePainter::paint_mouth_inside(const Canvas& canvas, const Placement& place) {
  raster_.set_target(canvas, place);
  raster_.forget_painted();
  // Grown a little up and down (less towards the corners, where the lips are thinnest): the
  // mouth's triangles, not painted, are bounded by chords over every other sample of the
  // lips, which can bulge past the opening's own outline; the lips, painted next, cover
  // what the growth strays beyond them.
  Strip grown = pose_.opening;
  for (std::size_t i = 0; i < grown.a.size(); ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(grown.a.size() - 1);
    const double by = kCavityGrowth * std::min(1.0, 4 * t * (1 - t));
    grown.a[i].y -= by;
    grown.b[i].y += by;
  }
  raster_.fill(grown, look_.cavity);
  const auto mapped = [&](const Strip& s) {
    Strip out;
    for (const FPoint p : s.a) out.a.push_back(warp_.mouth_point(pose_, p));
    for (const FPoint p : s.b) out.b.push_back(warp_.mouth_point(pose_, p));
    return out;
  };
  const MouthOutlines& m = pose_.mouth;
  if (m.tongue) raster_.fill(mapped(*m.tongue), look_.tongue);
  if (m.lower_teeth) raster_.fill(mapped(*m.lower_teeth), look_.teeth);
  if (m.upper_teeth) raster_.fill(mapped(*m.upper_teeth), look_.teeth);
  if (m.tongue_tip) raster_.fill(mapped(*m.tongue_tip), look_.tongue);
}

void PhotoFacePainter::paint(const Canvas& canvas, const animation::Pose& pose, bool over_last) {
  const Placement place = placement(canvas.width, canvas.height);
  if (!over_last || canvas != last_canvas_ || unchanging_width_ != canvas.width || unchanging_height_ != canvas.height) {
    last_moving_ = {0, 0, canvas.width, canvas.height};
    if (unchanging_width_ != canvas.width || unchanging_height_ != canvas.height) unchanging_.clear();
  }
  paint_unchanging(canvas, place);
  warp_.place(pose, pose_);
  const PhotoMesh& mesh = warp_.mesh();
  moved_.resize(mesh.points.size());
  for (std::size_t k = 0; k < mesh.points.size(); ++k)
    moved_[k] = std::abs(pose_.points[k].x - mesh.points[k].at.x) > 1e-6 || std::abs(pose_.points[k].y - mesh.points[k].at.y) > 1e-6;
  PixelBox painted;
  bool mouth_moved = false;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    if (mesh.in_mouth[i] && (moved_[t[0]] || moved_[t[1]] || moved_[t[2]])) mouth_moved = true;
  }
  // The mouth's inside first: the lips, painted next, cover whatever of it strays past them.
  if (mouth_moved && !pose_.opening.a.empty()) {
    paint_mouth_inside(canvas, place);
    painted |= raster_.painted();
  }
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    if (!(moved_[t[0]] || moved_[t[1]] || moved_[t[2]]) || (mesh.in_mouth[i] && mouth_moved)) continue;
    painted |= paint_triangle(canvas, place, t, {pose_.points[t[0]], pose_.points[t[1]], pose_.points[t[2]]});
  }
  last_canvas_ = canvas;
  last_moving_ = painted;
}

}  // namespace avspeech::display
