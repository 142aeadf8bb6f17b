#pragma once
// Moves a photo face's mesh for a pose: the same few parameters that move the drawn face.
// The drawn face (mouth_geometry, eye_geometry, brow_geometry) is fitted onto the picture at
// the pose the picture shows (PhotoLook::pose), and each feature of the picture follows how
// the drawn one changes from there:
// - the lips: the line between them moves as the drawn one does; their opening is the
//   picture's own, scaled as the drawn opening is, so it closes exactly when the drawn lips
//   touch (over the teeth the picture may show); each lip keeps the picture's thickness,
//   scaled as the drawn lip's;
// - the lids close towards the lower lid (which rises a little) as the drawn eye closes;
// - the brows move as the drawn ones; skin round the mouth, creases and the jaw line follow
//   their features in part;
// - then everything but the picture's border and the clothes turns with the head
//   (head_projection.hpp, with the face's units fitted onto the picture by its eyes).
// A pure function of the pose, the picture's landmarks and the face's look.
#include <vector>

#include "client/display/face_look.hpp"
#include "client/display/head_projection.hpp"
#include "client/display/mouth_geometry.hpp"
#include "client/display/photo_mesh.hpp"

namespace avspeech::display {

// A similarity transform: to = origin + scale * R(angle) * from.
struct Similarity {
  FPoint origin;
  double scale = 1, cos_angle = 1, sin_angle = 0;
  FPoint operator()(FPoint p) const {
    return {origin.x + scale * (cos_angle * p.x - sin_angle * p.y), origin.y + scale * (sin_angle * p.x + cos_angle * p.y)};
  }
  FPoint linear(FPoint v) const { return {scale * (cos_angle * v.x - sin_angle * v.y), scale * (sin_angle * v.x + cos_angle * v.y)}; }
  FPoint inverse(FPoint p) const {
    const double x = (p.x - origin.x) / scale, y = (p.y - origin.y) / scale;
    return {cos_angle * x + sin_angle * y, -sin_angle * x + cos_angle * y};
  }
};

// The head's turn near the mouth, as one map: the turn's local map at the mouth's centre.
struct MouthTurn {
  FPoint centre, at, along_x{1, 0}, along_y{0, 1};
  FPoint operator()(FPoint p) const {
    const double dx = p.x - centre.x, dy = p.y - centre.y;
    return {at.x + along_x.x * dx + along_y.x * dy, at.y + along_x.y * dx + along_y.y * dy};
  }
};

// The mesh's points for one pose, and the mouth's inside.
struct PhotoPose {
  std::vector<FPoint> points;  // the mesh's points, in the picture's pixels
  Strip opening;               // between the inner lips (a upper, b lower, left to right); empty when they touch
  MouthOutlines mouth;         // the drawn mouth for the pose (teeth, tongue), in face units
  HeadProjection head;
  MouthTurn mouth_turn;
};

class PhotoWarp {
 public:
  PhotoWarp(const PhotoLook& photo, const FaceLook& look, int width, int height);

  const PhotoMesh& mesh() const { return mesh_; }
  // For `pose` (clamped to the parameter ranges).
  void place(const animation::Pose& pose, PhotoPose& out) const;
  // A point of the drawn mouth (face units) where it lies on the picture for `out`'s pose.
  FPoint mouth_point(const PhotoPose& out, FPoint face_units) const;

 private:
  FPoint turned(const HeadProjection& head, FPoint picture) const;

  PhotoMesh mesh_;
  FaceLook look_;
  animation::Pose photo_pose_;
  double head_turn_share_ = 1;
  Similarity face_;   // face units onto the picture, fitted by the eyes
  Similarity mouth_;  // the drawn mouth at the picture's pose onto the picture's, fitted by the corners
  MouthOutlines rest_mouth_;
  std::array<Stroke, 2> rest_brows_;
  std::array<double, 2> rest_eye_opening_{};
  std::array<double, 2> brow_points_{};  // how many points each of the picture's brows has
};

}  // namespace avspeech::display
