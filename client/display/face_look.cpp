#include "client/display/face_look.hpp"

#include <stdexcept>
#include <string>

namespace avspeech::display {

void validate(const FaceLook& look) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0)) throw std::invalid_argument(std::string("face look: ") + name + " must be positive, got " + std::to_string(v));
  };
  positive(look.view_bottom - look.view_top, "view_bottom - view_top");
  positive(look.view_half_width, "view_half_width");
  positive(look.head_half_width, "head_half_width");
  positive(look.eye_width, "eye_width");
  positive(look.eye_height, "eye_height");
  positive(look.iris_radius, "iris_radius");
  positive(look.pupil_radius, "pupil_radius");
  positive(look.brow_width, "brow_width");
  positive(look.brow_thickness, "brow_thickness");
  positive(look.nose_width, "nose_width");
  positive(look.mouth_width, "mouth_width");
  positive(look.upper_lip_thickness, "upper_lip_thickness");
  positive(look.lower_lip_thickness, "lower_lip_thickness");
  positive(look.teeth_width, "teeth_width");
  if (look.max_opening < 0 || look.tooth_height < 0 || look.lower_tooth_height < 0)
    throw std::invalid_argument("face look: max_opening and tooth heights must not be negative");
  if (look.lid_rest < 0 || look.lid_rest >= 1)
    throw std::invalid_argument("face look: lid_rest must lie in [0, 1)");
}

}  // namespace avspeech::display
