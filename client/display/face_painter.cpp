#include "client/display/face_painter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "client/display/brow_geometry.hpp"
#include "client/display/eye_geometry.hpp"
#include "client/display/head_geometry.hpp"
#include "client/display/head_projection.hpp"
#include "client/display/mouth_geometry.hpp"
#include "client/display/nose_geometry.hpp"
#include "client/display/photo_face_painter.hpp"

namespace avspeech::display {
namespace {

using animation::Pose;

Rgba with_alpha(Rgba c, std::uint8_t a) {
  c.a = a;
  return c;
}
Rgba shade(Rgba c, double k) {  // k < 1 darker
  auto ch = [k](std::uint8_t v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v * k), 0L, 255L));
  };
  return {ch(c.r), ch(c.g), ch(c.b), c.a};
}
// A soft shape: `colour` at its centre, fading out to nothing at its outline.
Rgba fading(Rgba c) { return with_alpha(c, 0); }

// Where two shapes painted one over the other share an edge, a pixel on it keeps
// α(1 − α) of what lies beneath (up to a quarter, α being the later shape's share of it): the
// skin, inside the mouth. So what lies beneath is made the mouth's own. The lips' inner edges
// are painted grown by kUnderPixels, as the cavity or, where the lips touch, in the lips'
// colour; and at each corner, where the lips meet between the inner and the outer corner
// point, the mouth's silhouette (from the upper lip's outer edge to the lower lip's) is
// painted first, in the lips' colour, from the tip to kCornerReach pixels inside the inner
// corner, and kCornerInset pixels inside the silhouette's edge, so that it changes little of
// the edge's own blend with the skin (the tips, thinner than a pixel, still blend as drawn).
constexpr double kUnderPixels = 0.75;
constexpr double kCornerReach = 1.5;
constexpr double kCornerInset = 0.5;

// Half of each.
Rgba mix(Rgba a, Rgba b) {
  auto m = [](std::uint8_t x, std::uint8_t y) { return static_cast<std::uint8_t>((x + y + 1) / 2); };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b), 255};
}

// The mouth's silhouette, shrunk by `inset`, at both corners: its cells from the tip to
// `reach` inside the inner corner (face units).
std::array<Strip, 2> corners_of(const MouthOutlines& m, double reach, double inset) {
  const Strip silhouette = shrunk({m.upper_lip.a, m.lower_lip.b}, inset);
  const double inner_corner = std::abs(m.upper_lip.b.front().x);
  std::size_t cells = 1;
  while (cells + 1 < silhouette.a.size() && std::abs(silhouette.a[cells].x) > inner_corner - reach) ++cells;
  return {first_cells(silhouette, cells), last_cells(silhouette, cells)};
}

}  // namespace

namespace {

std::unique_ptr<PhotoFacePainter> photo_painter(const FaceLook& look) {
  if (!look.photo) return nullptr;
  auto picture = look.photo->image ? look.photo->image : std::make_shared<const RgbaImage>(load_image(look.photo->image_file));
  return std::make_unique<PhotoFacePainter>(look, std::move(picture));
}

}  // namespace

FacePainter::FacePainter(FaceLook look) : look_(look) {
  validate(look_);
  photo_ = photo_painter(look_);
}

FacePainter::~FacePainter() = default;
FacePainter::FacePainter(FacePainter&&) noexcept = default;
FacePainter& FacePainter::operator=(FacePainter&&) noexcept = default;

void FacePainter::set_look(const FaceLook& look) {
  validate(look);
  auto photo = photo_painter(look);  // (may throw: nothing is changed then)
  look_ = look;
  photo_ = std::move(photo);
  unchanging_.clear();
  last_canvas_ = {};
}

void FacePainter::set_antialiasing(bool on) {
  if (on != raster_.antialiasing()) {
    unchanging_.clear();
    last_canvas_ = {};
  }
  raster_.set_antialiasing(on);
}

FacePainter::Placement FacePainter::placement(int width, int height) const {
  if (photo_) return photo_->placement(width, height);
  const double view_h = look_.view_bottom - look_.view_top;
  const double view_w = 2 * look_.view_half_width;
  Placement p;
  p.scale = std::min(height / view_h, width / view_w);
  p.cx = width / 2.0;
  p.cy = height / 2.0 - (look_.view_top + look_.view_bottom) / 2 * p.scale;
  return p;
}

void FacePainter::paint_body() {
  const BodyOutlines body = body_outlines(look_);
  raster_.fill_convex(body.neck, look_.skin_shadow);
  raster_.fill(body.shirt, look_.shirt);
  raster_.fill(body.neck_base, look_.skin_shadow);
}

void FacePainter::paint_chin_shadow(const Pose& pose) {
  const Rgba shadow = with_alpha(shade(look_.skin_shadow, 0.86), 200);
  raster_.fill_radial(chin_shadow(pose, look_), shadow, fading(shadow));
}

void FacePainter::paint_hair_and_ears() {
  const FaceLook& L = look_;
  const HairOutlines hair = hair_outlines(L);
  raster_.fill(hair.behind, L.hair);
  raster_.stroke(hair.sheen, with_alpha(shade(L.hair, 1.35), 70));
  for (const EarOutline& ear : hair.ears) {
    raster_.fill(ear.outer, L.skin_shadow);
    raster_.fill(ear.inner, L.ear_inner);
  }
}

// The hair and the ears go into the unchanging layer when the head is still and the chin's
// shadow, painted after them, cannot reach them (anti-aliased edges reach up to two pixels further).
bool FacePainter::hair_and_ears_unchanging(const HeadProjection& head) const {
  return head.identity() && chin_shadow_clear_of_hair(look_, 2 / raster_.placement().scale);
}

void FacePainter::paint_head(const Pose& pose) {
  const HeadOutlines head = head_outlines(pose, look_);
  raster_.fill(head.outline, look_.skin);
  raster_.fill(head.fringe, look_.hair);
  for (const Ellipse& cheek : head.cheeks) raster_.fill_radial(cheek, look_.blush, fading(look_.blush));
}

void FacePainter::paint_eye(const Pose& pose, Side side) {
  const FaceLook& L = look_;
  const EyeOutlines eye = eye_outlines(pose, L, side);
  raster_.fill(eye.white, L.eye_white);
  raster_.fill(eye.iris_rim, shade(L.iris, 0.62));
  raster_.fill(eye.iris, L.iris);
  raster_.fill(eye.pupil, L.pupil);
  raster_.fill(eye.highlight, L.eye_highlight);
  raster_.fill(eye.surround, L.skin);
  raster_.fill(eye.upper_lid, L.lid);
  raster_.stroke(eye.crease, with_alpha(shade(L.lid, 0.82), 170));
  raster_.stroke(eye.lower_lid, with_alpha(shade(L.lid, 0.85), 200));
  raster_.stroke(eye.lashes, L.lash);
}

void FacePainter::paint_brow(const Pose& pose, Side side) { raster_.stroke(brow_outline(pose, look_, side), look_.brow); }

void FacePainter::paint_nose() {
  const NoseOutlines nose = nose_outlines(look_);
  raster_.stroke(nose.bridge_shadow, with_alpha(look_.nose, 70));
  for (const Stroke& wing : nose.wings) raster_.stroke(wing, look_.nose);
  raster_.stroke(nose.tip, look_.nose);
}

void FacePainter::paint_mouth(const Pose& pose) {
  const FaceLook& L = look_;
  const MouthOutlines m = mouth_outlines(pose, L);
  const double pixel = 1 / raster_.placement().scale;
  const Rgba lips = mix(L.upper_lip, L.lower_lip);
  for (const Strip& corner : corners_of(m, kCornerReach * pixel, kCornerInset * pixel)) raster_.fill(corner, lips);
  const Strip between_lips = m.opening ? *m.opening : Strip{m.upper_lip.b, m.lower_lip.a};
  raster_.fill(grown(between_lips, kUnderPixels * pixel), m.opening ? L.cavity : lips);
  if (m.tongue) raster_.fill(*m.tongue, L.tongue);
  if (m.lower_teeth) raster_.fill(*m.lower_teeth, L.teeth);
  raster_.fill(m.lower_lip, L.lower_lip);
  const Rgba sheen = with_alpha(shade(L.lower_lip, 1.12), 110);
  raster_.fill_radial(m.lower_lip_highlight, sheen, fading(sheen));
  if (m.upper_teeth) raster_.fill(*m.upper_teeth, L.teeth);
  if (m.tongue_tip) raster_.fill(*m.tongue_tip, L.tongue);
  raster_.fill(m.upper_lip, L.upper_lip);
  if (m.lip_line) raster_.stroke(*m.lip_line, L.lip_line);
  for (const Stroke& crease : m.creases) raster_.stroke(crease, with_alpha(L.lip_line, 150));
}

// ---------------------------------------------------------------------------------------
// drawing

void FacePainter::paint_unchanging(const Canvas& canvas, const PixelBox& box, bool with_hair) {
  const std::size_t row_bytes = static_cast<std::size_t>(canvas.width) * 4;
  if (!unchanging_.empty() && unchanging_width_ == canvas.width && unchanging_height_ == canvas.height &&
      unchanging_with_hair_ == with_hair) {
    const std::size_t offset = static_cast<std::size_t>(box.x0) * 4, bytes = static_cast<std::size_t>(box.x1 - box.x0) * 4;
    for (int y = box.y0; y < box.y1; ++y)
      std::memcpy(canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch + offset,
                  unchanging_.data() + y * row_bytes + offset, bytes);
    return;
  }
  raster_.set_projection({});
  raster_.fill(look_.background);
  paint_body();
  if (with_hair) paint_hair_and_ears();
  unchanging_.resize(row_bytes * canvas.height);
  for (int y = 0; y < canvas.height; ++y)
    std::memcpy(unchanging_.data() + y * row_bytes, canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch, row_bytes);
  unchanging_width_ = canvas.width;
  unchanging_height_ = canvas.height;
  unchanging_with_hair_ = with_hair;
}

void FacePainter::paint(const Canvas& canvas, const Pose& pose) { paint_frame(canvas, pose, false); }

void FacePainter::paint_over_last(const Canvas& canvas, const Pose& pose) { paint_frame(canvas, pose, true); }

// Outside the box the last frame's moving parts painted, the canvas holds the unchanging
// layer (after a whole paint, and by induction after each frame over it); setting the box
// back to the layer makes the whole canvas what paint() starts this frame's moving parts on.
void FacePainter::paint_frame(const Canvas& canvas, const Pose& pose, bool over_last) {
  if (photo_) return photo_->paint(canvas, pose, over_last);
  raster_.set_target(canvas, placement(canvas.width, canvas.height));
  const Pose p = pose.clamped();
  const HeadProjection head(p, look_);  // once per frame: its sines and cosines
  const bool with_hair = hair_and_ears_unchanging(head);
  const bool layer_made = !unchanging_.empty() && unchanging_width_ == canvas.width &&
                          unchanging_height_ == canvas.height && unchanging_with_hair_ == with_hair;
  paint_unchanging(canvas, over_last && layer_made && canvas == last_canvas_ ? last_moving_
                                                                               : PixelBox{0, 0, canvas.width, canvas.height},
                   with_hair);
  raster_.forget_painted();
  // Everything of the head from here on turns with it.
  raster_.set_projection(head);
  paint_chin_shadow(p);
  if (!with_hair) paint_hair_and_ears();
  paint_head(p);
  for (const Side side : {Side::left, Side::right}) paint_eye(p, side);
  for (const Side side : {Side::left, Side::right}) paint_brow(p, side);
  paint_nose();
  paint_mouth(p);
  raster_.set_projection({});
  last_canvas_ = canvas;
  last_moving_ = raster_.painted();
}

}  // namespace avspeech::display
