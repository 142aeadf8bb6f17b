#pragma once
// The lips of the photo face on its pixels: each frame of a poses file (`avspeech render
// --poses`) drawn with the photo face, its mouth's inside (cavity, teeth, tongue) in a colour
// nothing else has; a frame's lips are shut when not one pixel of that colour shows. The frames then go through
// check_lips (acoustic_check.hpp) as any motion model's, with lip_closure 1 (shut) or 0.
#include <string>
#include <vector>

#include "bench/acoustic/acoustic_check.hpp"

namespace avspeech::acoustic {

std::vector<PoseFrame> photo_pixel_frames(const std::string& poses_path, const std::string& face_file);

}  // namespace avspeech::acoustic
