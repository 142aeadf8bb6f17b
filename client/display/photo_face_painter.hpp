#pragma once
// A photo face painted for a pose: the picture, fitted into the canvas, with its mesh warped
// by the pose (photo_warp.hpp) and the mouth's inside drawn where the lips part (a dark
// cavity, the teeth and the tongue of the drawn mouth, fitted onto the picture's). The
// picture at rest is painted once per size into an unchanging layer; each frame paints again
// only the triangles that moved, over that layer.
#include <array>
#include <memory>
#include <vector>

#include "client/display/coverage_raster.hpp"
#include "client/display/face_look.hpp"
#include "client/display/photo_warp.hpp"
#include "client/display/rgba_image.hpp"

namespace avspeech::display {

class PhotoFacePainter {
 public:
  // `look`: its photo's landmarks, and the drawn face whose geometry moves them.
  PhotoFacePainter(const FaceLook& look, std::shared_ptr<const RgbaImage> picture);

  // paint() and paint_over_last() as FacePainter's.
  void paint(const Canvas& canvas, const animation::Pose& pose, bool over_last);
  // The picture on a canvas of this size: pixel p of the picture lands at cx + p * scale.
  Placement placement(int width, int height) const;
  const PhotoWarp& warp() const { return warp_; }
  // The mesh's points for the last pose painted, in the picture's pixels.
  const PhotoPose& last_pose() const { return pose_; }

 private:
  void paint_unchanging(const Canvas& canvas, const Placement& place);
  void paint_mouth_inside(const Canvas& canvas, const Placement& place);
  // Mesh triangle `t` painted with its picture, its corners `at` (the picture's pixels).
  PixelBox paint_triangle(const Canvas& canvas, const Placement& place, const std::array<int, 3>& t,
                          const std::array<FPoint, 3>& at) const;

  FaceLook look_;
  std::shared_ptr<const RgbaImage> picture_;
  PhotoWarp warp_;
  CoverageRaster raster_;
  PhotoPose pose_;
  std::vector<std::uint8_t> unchanging_;
  int unchanging_width_ = 0, unchanging_height_ = 0;
  Canvas last_canvas_;
  PixelBox last_moving_;
  std::vector<bool> moved_;
};

}  // namespace avspeech::display
