#pragma once
// A 2D parametric face for a given Pose, painted into RGBA pixels at any size, with no
// window system: the native display paints SDL surfaces through it (face_renderer.hpp), the
// browser display a WebAssembly buffer that becomes the canvas's image.
//
// The face's parts are outlines made by pure functions of the pose and the face's look
// (head_geometry, eye_geometry, brow_geometry, nose_geometry, mouth_geometry); this class
// only fills and strokes them, in their colours, on the CPU at the output resolution through
// a CoverageRaster (exact-coverage anti-aliasing). The parts that no pose moves (background,
// neck, shirt, hair, ears) are painted once per size into a cached layer that each frame
// starts from.
//
// Drawing order (back to front): background, shirt, neck, ears, hair, head, cheeks, eyes
// (white, iris, pupil, skin mask, lids, lashes), brows, nose, mouth (cavity, tongue, lower
// teeth, lower lip, upper teeth, upper lip, lip line).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "client/display/coverage_raster.hpp"
#include "client/display/face_look.hpp"
#include "client/display/head_projection.hpp"
#include "common/animation/pose.hpp"

namespace avspeech::display {

class PhotoFacePainter;

class FacePainter {
 public:
  // A look with a photo (FaceLook::photo) paints that photo's face (photo_face_painter.hpp),
  // its picture read from its file unless the look carries it already. Throws
  // std::runtime_error if the picture cannot be read.
  explicit FacePainter(FaceLook look);
  ~FacePainter();
  FacePainter(FacePainter&&) noexcept;
  FacePainter& operator=(FacePainter&&) noexcept;

  const FaceLook& look() const { return look_; }
  // validate()s the look first.
  void set_look(const FaceLook& look);

  // On by default; off paints every pixel in the colour of the shape covering its centre
  // (for comparisons and tests).
  void set_antialiasing(bool on);
  bool antialiasing() const { return raster_.antialiasing(); }
  // How edges are smoothed, for benchmark reports.
  std::string antialiasing_method() const { return raster_.antialiasing_method(); }

  // Paints the face for `pose` (clamped to the parameter ranges) over the whole canvas
  // (R, G, B, A bytes per pixel).
  void paint(const Canvas& canvas, const animation::Pose& pose);
  // The same into a canvas that still holds, untouched, the last frame this painter painted
  // (same pixels, pitch and size): only the box the last frame's moving parts covered is set
  // back to the unchanging layer before this frame's are painted, so the result is paint()'s
  // to the byte, at a fraction of its cost on large canvases. Any other canvas is painted
  // whole. For owners of the pixels, such as the browser display's image: not for surfaces
  // that something else draws on between frames (the native display's overlays).
  void paint_over_last(const Canvas& canvas, const animation::Pose& pose);

  // Where the face goes in an output: the head centre and how many pixels a face unit is.
  using Placement = display::Placement;
  Placement placement(int width, int height) const;

 private:
  void paint_frame(const Canvas& canvas, const animation::Pose& pose, bool over_last);
  // The layer no pose changes, painted into the cache for this size when needed, copied into
  // `box` of the canvas.
  void paint_unchanging(const Canvas& canvas, const PixelBox& box, bool with_hair);
  // Whether the hair and ears can be in the unchanging layer: the head does not move (`head`
  // is the frame's projection), and the chin's shadow cannot reach them.
  bool hair_and_ears_unchanging(const HeadProjection& head) const;

  void paint_body();
  void paint_hair_and_ears();
  void paint_chin_shadow(const animation::Pose& pose);
  void paint_head(const animation::Pose& pose);
  void paint_eye(const animation::Pose& pose, Side side);
  void paint_brow(const animation::Pose& pose, Side side);
  void paint_nose();
  void paint_mouth(const animation::Pose& pose);

  FaceLook look_;
  CoverageRaster raster_;  // shapes in face units, painted into the current canvas

  // the unchanging layer, for one size (empty: paint it again)
  std::vector<std::uint8_t> unchanging_;
  int unchanging_width_ = 0, unchanging_height_ = 0;
  bool unchanging_with_hair_ = false;

  // the last frame: its canvas, and the box its moving parts painted over the unchanging layer
  Canvas last_canvas_;
  PixelBox last_moving_;

  std::unique_ptr<PhotoFacePainter> photo_;  // for a photo face: what paints it
};

}  // namespace avspeech::display
