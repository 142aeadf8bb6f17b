#include "client/display/photo_warp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "client/display/brow_geometry.hpp"
#include "client/display/eye_geometry.hpp"

namespace avspeech::display {
namespace {

// A crease above the lid moves this share of its brow's motion (besides its share of the lid's);
constexpr double kCreaseBrowShare = 0.5;
// The least width of the mouth, as a share of the picture's (lips rounded from a smile keep
// about two thirds of its width).
constexpr double kLeastMouthWidthShare = 0.6;
// The least gap between the upper lip and the nose, as a share of the picture's.
constexpr double kLeastLipNoseGapShare = 0.4;

FPoint operator+(FPoint a, FPoint b) { return {a.x + b.x, a.y + b.y}; }
FPoint operator-(FPoint a, FPoint b) { return {a.x - b.x, a.y - b.y}; }
FPoint operator*(FPoint a, double k) { return {a.x * k, a.y * k}; }
double length(FPoint v) { return std::hypot(v.x, v.y); }
FPoint mean(const Contour& a, const Contour& b) {
  FPoint sum;
  for (const FPoint p : a) sum = sum + p;
  for (const FPoint p : b) sum = sum + p;
  return sum * (1.0 / static_cast<double>(a.size() + b.size()));
}

// The similarity that takes `from_a` to `to_a` and `from_b` to `to_b`.
Similarity fitted(FPoint from_a, FPoint from_b, FPoint to_a, FPoint to_b) {
  const FPoint from = from_b - from_a, to = to_b - to_a;
  Similarity s;
  s.scale = length(to) / length(from);
  const double angle = std::atan2(to.y, to.x) - std::atan2(from.y, from.x);
  s.cos_angle = std::cos(angle);
  s.sin_angle = std::sin(angle);
  s.origin = to_a - s.linear(from_a);
  return s;
}

FPoint at_sample(const Contour& c, double sample) {
  const int i = std::clamp(static_cast<int>(sample), 0, static_cast<int>(c.size()) - 2);
  const double t = sample - i;
  return c[i] + (c[i + 1] - c[i]) * t;
}

// Where a contour is at the fraction u (0 its left end, 1 its right end) of its points.
FPoint at_fraction(const Contour& c, double u) {
  const bool reversed = c.front().x > c.back().x;
  return at_sample(c, (reversed ? 1 - u : u) * static_cast<double>(c.size() - 1));
}

double eye_opening(const animation::Pose& pose, const FaceLook& look, Side side) {
  const EyeOutlines eye = eye_outlines(pose, look, side);
  const Contour& lid = eye.upper_lid.b;
  const Contour& bottom = eye.white.b;
  return std::max(0.0, bottom[bottom.size() / 2].y - lid[lid.size() / 2].y);
}

}  // namespace

PhotoWarp::PhotoWarp(const PhotoLook& photo, const FaceLook& look, int width, int height)
    : mesh_(build_photo_mesh(photo, width, height)),
      look_(look),
      photo_pose_(photo.pose.clamped()),
      head_turn_share_(photo.head_turn_share) {
  const FPoint left_eye = mean(photo.eye_upper[0], photo.eye_lower[0]);
  const FPoint right_eye = mean(photo.eye_upper[1], photo.eye_lower[1]);
  if (!(look.eye_dx > 0)) throw std::invalid_argument("photo face: its look's eye_dx must be positive");
  if (!(right_eye.x - left_eye.x >= 2))
    throw std::invalid_argument("photo landmarks: the left eye must lie left of the right one, apart");
  face_ = fitted({-look.eye_dx, look.eye_y}, {look.eye_dx, look.eye_y}, left_eye, right_eye);
  rest_mouth_ = mouth_outlines(photo_pose_, look);
  if (!(rest_mouth_.upper_lip.a.back().x - rest_mouth_.upper_lip.a.front().x > 0))
    throw std::invalid_argument("photo face: the drawn mouth has no width at the photograph's pose");
  mouth_ = fitted(rest_mouth_.upper_lip.a.front(), rest_mouth_.upper_lip.a.back(), mesh_.lips[0].front(),
                  mesh_.lips[0].back());
  for (const Similarity* fit : {&face_, &mouth_})
    if (!(std::isfinite(fit->scale) && fit->scale > 0 && std::isfinite(fit->origin.x) && std::isfinite(fit->origin.y)))
      throw std::invalid_argument("photo landmarks: the eyes or the mouth's corners cannot be fitted (do they coincide?)");
  for (const Side side : {Side::left, Side::right}) {
    const auto s = static_cast<std::size_t>(side == Side::right);
    rest_brows_[s] = brow_outline(photo_pose_, look, side);
    rest_eye_opening_[s] = eye_opening(photo_pose_, look, side);
    brow_points_[s] = static_cast<double>(photo.brow[s].size());
  }
}

FPoint PhotoWarp::turned(const HeadProjection& head, FPoint picture) const {
  return head.identity() ? picture : face_(head(face_.inverse(picture)));
}

FPoint PhotoWarp::mouth_point(const PhotoPose& out, FPoint face_units) const { return out.mouth_turn(mouth_(face_units)); }

void PhotoWarp::place(const animation::Pose& raw_pose, PhotoPose& out) const {
  const animation::Pose pose = raw_pose.clamped();
  animation::Pose turn = pose;
  for (const auto p : {animation::PoseParam::head_yaw, animation::PoseParam::head_pitch, animation::PoseParam::head_roll})
    turn[p] *= head_turn_share_;
  out.head = HeadProjection(turn, look_);
  out.mouth_turn = {};
  out.mouth = mouth_outlines(pose, look_);
  const MouthOutlines& now = out.mouth;
  const MouthOutlines& rest = rest_mouth_;

  // The lips, at every drawn sample.
  std::array<Contour, 4> lips;
  for (auto& c : lips) c.resize(kMouthSamples);
  for (int i = 0; i < kMouthSamples; ++i) {
    const FPoint mid_now = (now.upper_lip.b[i] + now.lower_lip.a[i]) * 0.5;
    const FPoint mid_rest = (rest.upper_lip.b[i] + rest.lower_lip.a[i]) * 0.5;
    const FPoint photo_mid = (mesh_.lips[1][i] + mesh_.lips[2][i]) * 0.5;
    const FPoint mid = photo_mid + mouth_.linear(mid_now - mid_rest);
    // The opening's half height: the picture's, changed by as much as the drawn one changes
    // (scaled onto the picture); none when the drawn lips touch.
    const double half_now = now.opening ? length(now.upper_lip.b[i] - now.lower_lip.a[i]) / 2 : 0;
    const double half_rest = length(rest.upper_lip.b[i] - rest.lower_lip.a[i]) / 2;
    const FPoint photo_half = (mesh_.lips[1][i] - mesh_.lips[2][i]) * 0.5;  // from the line between the lips to the upper one
    const double photo_half_length = length(photo_half);
    const FPoint up = photo_half_length > 1e-9 ? photo_half * (1 / photo_half_length) : mouth_.linear({0, -1}) * (1 / mouth_.scale);
    const double half = now.opening ? std::max(0.0, photo_half_length + mouth_.scale * (half_now - half_rest)) : 0.0;
    lips[1][i] = mid + up * half;
    lips[2][i] = mid - up * half;
    const auto thickening = [](double thickness_now, double thickness_rest) {
      return thickness_rest > 1e-9 ? std::clamp(thickness_now / thickness_rest, 0.25, 4.0) : 1.0;
    };
    lips[0][i] = lips[1][i] + (mesh_.lips[0][i] - mesh_.lips[1][i]) *
                                  thickening(length(now.upper_lip.a[i] - now.upper_lip.b[i]),
                                             length(rest.upper_lip.a[i] - rest.upper_lip.b[i]));
    lips[3][i] = lips[2][i] + (mesh_.lips[3][i] - mesh_.lips[2][i]) *
                                  thickening(length(now.lower_lip.b[i] - now.lower_lip.a[i]),
                                             length(rest.lower_lip.b[i] - rest.lower_lip.a[i]));
  }
  // The corners are the four contours' one point each.
  for (const int i : {0, kMouthSamples - 1}) lips[1][i] = lips[2][i] = lips[3][i] = lips[0][i] = (lips[1][i] + lips[2][i]) * 0.5;
  // Across, the lips spread evenly between their corners, as the picture's do (its contours
  // are sampled evenly in x): the drawn mouth's samples, rounded, bunch up in the middle until
  // one passes the next, which folded the picture's lips.
  {
    const double left = lips[0].front().x, right = lips[0].back().x;
    for (auto& c : lips)
      for (int i = 1; i < kMouthSamples - 1; ++i) c[i].x = left + (right - left) * i / (kMouthSamples - 1);
  }
  // The mouth narrows to no less than a share of the picture's own width: the drawn mouth,
  // rounded from a wide smile, narrowed the picture's to a few pixels, which folded its lips.
  {
    const double width = lips[0].back().x - lips[0].front().x;
    const double least = kLeastMouthWidthShare * (mesh_.lips[0].back().x - mesh_.lips[0].front().x);
    if (width < least) {
      const double centre = (lips[0].back().x + lips[0].front().x) / 2, widening = least / std::max(width, 1e-9);
      for (auto& c : lips)
        for (auto& p : c) p.x = centre + (p.x - centre) * widening;
    }
  }
  // The upper lip stays below the nose, where the skin between is anchored, by at least the
  // share of their gap in the picture that the skin needs.
  const double below_nose = mesh_.nose_bottom + kLeastLipNoseGapShare * (mesh_.lips[0][kMouthSamples / 2].y - mesh_.nose_bottom);
  for (auto& p : lips[0]) p.y = std::max(p.y, below_nose);
  for (auto& p : lips[1]) p.y = std::max(p.y, below_nose);
  const FPoint chin = lips[3][kMouthSamples / 2] - mesh_.lips[3][kMouthSamples / 2];

  // The lids: the upper closes onto the lower, which rises by a share of the closing.
  std::array<Contour, 4> lids;
  std::array<Stroke, 2> brows;
  for (const Side side : {Side::left, Side::right}) {
    const auto s = static_cast<std::size_t>(side == Side::right);
    const double open = rest_eye_opening_[s] > 1e-9
                            ? std::clamp(eye_opening(pose, look_, side) / rest_eye_opening_[s], 0.0, 1.3)
                            : 1.0;
    const Contour& upper = mesh_.lids[s * 2];
    const Contour& lower = mesh_.lids[s * 2 + 1];
    lids[s * 2].resize(kLidSamples);
    lids[s * 2 + 1].resize(kLidSamples);
    for (int i = 0; i < kLidSamples; ++i) {
      const FPoint gap = upper[i] - lower[i];
      const FPoint raised = lower[i] + gap * (0.15 * (1 - std::min(open, 1.0)));
      lids[s * 2 + 1][i] = raised;
      lids[s * 2][i] = raised + gap * open;
    }
    brows[s] = brow_outline(pose, look_, side);
  }
  // How far each brow moves on average (the creases below it follow it in part).
  std::array<FPoint, 2> brow_moves{};
  for (std::size_t s = 0; s < 2; ++s) {
    for (int k = 0; k <= 4; ++k)
      brow_moves[s] = brow_moves[s] + face_.linear(at_fraction(brows[s].points, k / 4.0) - at_fraction(rest_brows_[s].points, k / 4.0)) * 0.2;
  }

  out.points.resize(mesh_.points.size());
  for (std::size_t k = 0; k < mesh_.points.size(); ++k) {
    const MeshPoint& p = mesh_.points[k];
    FPoint& q = out.points[k];
    switch (p.role) {
      case PointRole::fixed:
      case PointRole::head:
        q = p.at;
        break;
      case PointRole::lip:
        q = at_sample(lips[p.contour], p.sample);
        break;
      case PointRole::lid:
        q = at_sample(lids[p.contour], p.sample);
        break;
      case PointRole::brow: {
        const auto side = static_cast<std::size_t>(p.contour);
        const double u = brow_points_[side] > 1 ? p.sample / (brow_points_[side] - 1) : 0.5;
        q = p.at + face_.linear(at_fraction(brows[side].points, u) - at_fraction(rest_brows_[side].points, u));
        break;
      }
      case PointRole::skin: {
        const FPoint lip = at_sample(lips[p.contour], p.sample);
        const FPoint anchor = p.anchor_with_chin ? p.anchor + chin : p.anchor;
        q = lip + (anchor - lip) * p.share;
        break;
      }
      case PointRole::crease:
        q = p.at + (at_sample(lids[p.contour], p.sample) - at_sample(mesh_.lids[p.contour], p.sample)) * p.share +
            brow_moves[static_cast<std::size_t>(p.contour / 2)] * kCreaseBrowShare;
        break;
      case PointRole::jaw:
        q = p.at + chin * p.share;
        break;
      case PointRole::between:  // placed below, between their ends
        break;
    }
  }
  // Then the head's turn, for all but the border and the clothes.
  if (!out.head.identity()) {
    // The mouth turns as one piece, by the turn's local map at its centre: turned point by
    // point, the nose's bump on the head's surface shifted its middle more than its sides, and
    // a rounded mouth, turned far, folded its own lips.
    const FPoint centre = (mesh_.lips[0].front() + mesh_.lips[0].back()) * 0.5;
    const FPoint at = turned(out.head, centre);
    out.mouth_turn = {centre, at, turned(out.head, centre + FPoint{1, 0}) - at, turned(out.head, centre + FPoint{0, 1}) - at};
    for (std::size_t k = 0; k < mesh_.points.size(); ++k) {
      const PointRole role = mesh_.points[k].role;
      if (role == PointRole::fixed || role == PointRole::between) continue;
      out.points[k] = role == PointRole::lip ? out.mouth_turn(out.points[k]) : turned(out.head, out.points[k]);
    }
  }
  // Points made to split an edge lie halfway between its ends, turned or not (each is made
  // after both its ends, so an end that is itself such a point is placed first).
  for (std::size_t k = 0; k < mesh_.points.size(); ++k)
    if (mesh_.points[k].role == PointRole::between)
      out.points[k] = (out.points[mesh_.points[k].contour] + out.points[static_cast<std::size_t>(mesh_.points[k].sample)]) * 0.5;
  out.opening.a.clear();
  out.opening.b.clear();
  if (now.opening) {
    for (int i = 0; i < kMouthSamples; ++i) {
      out.opening.a.push_back(out.mouth_turn(lips[1][i]));
      out.opening.b.push_back(out.mouth_turn(lips[2][i]));
    }
  }
}

}  // namespace avspeech::display
