#pragma once
// The triangle mesh laid over a photo face's picture (as DECface laid one over a photograph):
// its points are the landmarks, a ring of skin points round the mouth, creases above the
// lids and the picture's border, each with the part of the face whose motion it follows;
// its triangles are the Delaunay triangulation of the points, with the contours of the lips
// and lids made edges of it (split where they were not), so that the mouth's inside is a set
// of whole triangles. photo_warp.hpp moves the points for a pose.
#include <array>
#include <cstdint>
#include <vector>

#include "client/display/photo_look.hpp"

namespace avspeech::display {

// What a mesh point's motion follows.
enum class PointRole : std::uint8_t {
  fixed,    // the picture's border, the neck and clothes: never moves
  head,     // moves with the head only: hair, the jaw beside the eyes, the nose
  lip,      // on a lip contour (contour 0 upper outer, 1 upper inner, 2 lower inner, 3 lower outer)
  lid,      // on a lid (contour: side * 2 + 0 upper, 1 lower)
  brow,     // on a brow (contour: side)
  skin,     // near the lips: `share` of the way from lip `contour` at `sample` to `anchor`
  crease,   // above an upper lid: `share` of the motion of lid `contour` at `sample`
  jaw,      // the jaw line below the mouth: `share` of the chin's motion
  between,  // made to split a contour's edge: halfway between points `contour` and `sample`
};

struct MeshPoint {
  FPoint at;  // at the picture's own pose, in its pixels
  PointRole role = PointRole::fixed;
  int contour = 0;
  double sample = 0;  // where along the contour, in its samples (a lip's: kMouthSamples of them)
  double share = 1;
  // Skin: the far end of the line it lies on from its lip point, which stays where it is
  // (towards the nose or the cheek) or moves with the chin; so the skin stays between them
  // however far the lip moves.
  FPoint anchor;
  bool anchor_with_chin = false;
};

// The lids are resampled to this many points, the upper across from the lower.
inline constexpr int kLidSamples = 9;
// The lips are sampled at every other one of the drawn mouth's kMouthSamples (mouth_geometry.hpp).
inline constexpr int kLipSampleStep = 2;

struct PhotoMesh {
  std::vector<MeshPoint> points;
  std::vector<std::array<int, 3>> triangles;  // each of positive area at the picture's own pose
  std::vector<bool> in_mouth;                 // per triangle: inside the lips, drawn as the mouth's inside
  int width = 0, height = 0;                  // the picture's size: the border the mesh spans
  double nose_bottom = 0;                     // the lowest of the nose's points (y): the upper lip stays below it
  // The picture's contours resampled (lids: kLidSamples; lips: kMouthSamples, evenly along x
  // from corner to corner; brows: as given).
  std::array<Contour, 4> lips;
  std::array<Contour, 4> lids;  // side * 2 + 0 upper, 1 lower
};

// Throws std::invalid_argument if a landmark lies outside the picture, two points lie on one
// another, or a lip's or lid's contour cannot be made an edge (contours that cross).
PhotoMesh build_photo_mesh(const PhotoLook& photo, int width, int height);

// Twice the signed area of triangle abc: positive when it turns clockwise on the screen (y down).
inline double doubled_area(FPoint a, FPoint b, FPoint c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

}  // namespace avspeech::display
