#pragma once
// The head's turn in the drawing. The face is drawn flat, in face units (y down, the head's
// centre at the origin); each point is given a depth on the head's surface (an ellipsoid of
// the look's head_depth, with the nose standing out of it; points beyond the outline, the
// ears and hair, lie in the outline's plane), turned with the head (yaw about its vertical
// axis, then pitch and roll about the neck's pivot), raised by head_rise, and seen straight
// on. So features nearer the viewer move further (the nose more than the eyes, the ears the
// other way), and the outline foreshortens. A pure function of the pose and the look.
#include "client/display/face_look.hpp"
#include "client/display/outline.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

class HeadProjection {
 public:
  HeadProjection() = default;  // straight ahead: every point stays where it is
  HeadProjection(const animation::Pose& pose, const FaceLook& look);

  bool identity() const { return identity_; }
  // (In the header, so that the raster's loop over a shape's points inlines it: called out
  // of line, its two-double result went through memory into one register, a store-to-load
  // forwarding stall per point.)
  FPoint operator()(FPoint p) const {
    if (identity_) return p;
    const double z = depth(p);
    // yaw: the front turns towards +x (the face's own left, the viewer's right)
    const double x1 = p.x * cos_yaw_ + z * sin_yaw_;
    const double z1 = z * cos_yaw_ - p.x * sin_yaw_;
    // pitch about the pivot: raising the face moves its front up (-y)
    const double y0 = p.y - pivot_y_;
    const double y1 = y0 * cos_pitch_ - z1 * sin_pitch_;
    // roll about the pivot: the top goes towards +x
    const double x2 = x1 * cos_roll_ - y1 * sin_roll_;
    const double y2 = x1 * sin_roll_ + y1 * cos_roll_;
    return {x2, y2 + pivot_y_ - rise_};
  }
  // How much the projection stretches a small shape at `p` along x and along y (for the soft
  // shapes the raster fills by their centre and radii).
  FPoint scale_at(FPoint p) const;
  // The depth given to a face point (0 on the outline's plane, positive towards the viewer).
  double depth(FPoint p) const;

 private:
  bool identity_ = true;
  double per_half_width_ = 1, per_half_height_ = 1, depth_ = 0;  // (reciprocals: multiplied per point)
  double nose_x_ = 0, nose_y_ = 0, nose_depth_ = 0, per_nose_reach_ = 1;
  double pivot_y_ = 0, rise_ = 0;
  double cos_yaw_ = 1, sin_yaw_ = 0, cos_pitch_ = 1, sin_pitch_ = 0, cos_roll_ = 1, sin_roll_ = 0;
};

}  // namespace avspeech::display
