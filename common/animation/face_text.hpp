#pragma once
// A face (FaceParts) as plain "key value" lines, one value per line, so that a program
// without protobuf can read a face file's content: the browser display's WebAssembly gets
// the face this way from avspeechd (GET /face/NAME), which reads the data file itself with
// FaceModel::load (the one reader of the schema). Every number is written exactly
// (round-trip precision), so the browser's face is the native display's to the last bit.
//
//   name default
//   viseme.PP.jaw 0.02            (viseme, pose parameter)
//   dominance.PP.lips 0.9          (viseme, lips or jaw)
//   expression.happy.mouth_corners 0.7
//   motion.lip_spring_omega 100    (MotionTunables, in its own units)
//   colour.skin #f6d0b2
//   proportion.mouth_width 0.23
//   photo.image astronaut-face.png   (a photo face: its picture's file name, the picture apart)
//   photo.head_turn_share 0.4
//   photo.pose.jaw 0.12
//   photo.landmark.nose 124 104 123.5 116 ...   (x y pairs in the picture's pixels)
#include <string>
#include <string_view>

#include "common/animation/face_model.hpp"

namespace avspeech::animation {

std::string face_text(const FaceModel& face);

// Throws std::runtime_error naming the line for an unknown key or a value that is not one;
// the values themselves are checked by FaceModel's constructor, which also refuses a motion
// tunable whose line is missing (face_text writes every one).
FaceParts face_parts_from_text(std::string_view text);

}  // namespace avspeech::animation
