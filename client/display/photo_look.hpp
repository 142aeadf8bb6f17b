#pragma once
// A photo face's landmarks (face.proto's PhotoLook), checked, in the picture's pixels, and
// the picture itself. "left" and "right" are the viewer's; each contour runs from the
// viewer's left to the right (the hair: from the jaw's right end over the top to its left end).
#include <array>
#include <memory>
#include <string>

#include "client/display/outline.hpp"
#include "client/display/rgba_image.hpp"
#include "common/animation/face_model.hpp"

namespace avspeech::display {

struct PhotoLook {
  std::string image_file;
  // Decoded from image_file when a FacePainter is made for the look, unless it is given
  // already (the browser, which has no files: avs_engine_photo).
  std::shared_ptr<const RgbaImage> image;
  Contour lips_upper_outer, lips_upper_inner, lips_lower_inner, lips_lower_outer;  // corner to corner
  std::array<Contour, 2> eye_upper, eye_lower;  // [0] the left eye, [1] the right one; corner to corner
  std::array<Contour, 2> brow;
  Contour nose, jaw, hair, neck;
  animation::Pose pose;  // the mouth and lids the picture shows
  double head_turn_share = 1;  // of the head's turn (yaw, pitch, roll) the flat picture takes
};

// Throws std::invalid_argument naming what is wrong: a landmark missing or unknown, too few
// points, corners that the lips' or an eye's contours do not share, a mouth or eyes whose
// corners are not left to right, an upper contour passing below its lower one.
PhotoLook photo_look_from(const animation::PhotoParts& parts);

}  // namespace avspeech::display
