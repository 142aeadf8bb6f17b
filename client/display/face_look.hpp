#pragma once
// What a face looks like, independent of what it says: colours, proportions and the
// coefficients by which the features follow the pose, as plain data filled in from a face
// data file by name (face.proto's FaceLook). The file gives every one: their values, and
// the reasons for them, live there (data/faces/default.json), not here.
//
// Geometry is in face units: 1.0 is the height of the head outline (crown to chin at rest),
// the origin is the centre of the head, +x to the viewer's right, +y down (as on screen).
// Horizontal feature positions are distances from the centre line (eyes, brows, cheeks are
// mirrored).
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "client/display/photo_look.hpp"

namespace avspeech::display {

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
  friend bool operator==(const Rgba&, const Rgba&) = default;
};

struct FaceLook {
  // ---- colours ----
  Rgba background{};
  Rgba skin{};
  Rgba skin_shadow{};  // neck, ears, nose shading
  Rgba ear_inner{};
  Rgba blush{};  // centre of the cheek gradient; fades to transparent
  Rgba hair{};
  Rgba shirt{};
  Rgba eye_white{};
  Rgba iris{};
  Rgba pupil{};
  Rgba eye_highlight{};
  Rgba lid{};
  Rgba lash{};
  Rgba brow{};
  Rgba nose{};
  Rgba upper_lip{};
  Rgba lower_lip{};
  Rgba lip_line{};  // where closed lips meet
  Rgba cavity{};
  Rgba teeth{};
  Rgba tongue{};

  // ---- framing ----
  // The region of face units that is fitted (aspect preserved, centred) into the output.
  double view_top{};
  double view_bottom{};
  double view_half_width{};

  // ---- head ----
  double head_half_width{};
  double chin_taper{};  // how much narrower the lower half gets towards the chin
  double chin_drop{};  // how far the chin moves down at jaw = 1
  double hairline{};  // hairline height at the centre of the forehead
  double hair_volume{};  // hair beyond the head outline
  double ear_y{};
  double ear_half_width{};
  double ear_half_height{};
  double neck_half_width{};
  double shoulders_y{};  // top of the shirt
  // How the head turns in the drawing (head_projection.hpp): the head's half depth front to
  // back, the nose tip's rise above it, and the neck's pivot the head nods and tilts about.
  double head_depth{};
  double nose_depth{};
  double neck_pivot_y{};

  // ---- eyes ----
  double eye_y{};
  double eye_dx{};  // centre line to eye centre
  double eye_width{};
  double eye_height{};
  double iris_radius{};
  double pupil_radius{};
  double lid_rest{};  // share of the eye the upper lid covers when open
  double lash_width{};
  double eye_tilt{};  // how much higher the outer corners are than the inner ones
  double eyeball_radius{};  // the iris moves over a ball this big as the eyes turn (gaze)

  // ---- brows ----
  double brow_y{};  // above the eye centre (negative = up)
  double brow_width{};
  double brow_thickness{};
  double brow_raise_range{};
  double brow_furrow_range{};
  double brow_arch{};  // the arch's height above the line between the brow's ends
  double brow_arch_raise{};  // ... and how much higher it gets at brow_raise = +1
  double brow_furrow_pull{};  // the inner end's move towards the nose at brow_furrow = 1

  // ---- nose ----
  double nose_y{};
  double nose_width{};

  // ---- mouth (at rest, spread 0) ----
  double mouth_y{};
  double mouth_width{};
  double upper_lip_thickness{};
  double lower_lip_thickness{};
  double max_opening{};  // inner lip gap at jaw = 1
  double tooth_height{};  // visible upper incisors at teeth = 1
  double lower_tooth_height{};
  double teeth_width{};  // width of the visible front teeth arch
  double corner_range{};  // corner lift at mouth_corners = +1

  // ---- how the mouth's shape follows the pose (shares, unless in face units) ----
  // The mouth's outer width grows by this share at spread +1 and shrinks by the next at
  // spread -1 (rounded lips gather); protrusion and an open jaw narrow it further.
  double mouth_spread_widening{};
  double mouth_rounding_narrowing{};
  double mouth_protrusion_narrowing{};
  double mouth_jaw_narrowing{};
  // The opening's half-width as a share of the mouth's, and how much rounding narrows it.
  double mouth_inner_width{};
  double mouth_rounded_inner_narrowing{};
  // How round the inner lips are: this much of a rounded spread (-1) and of protrusion.
  double lip_rounding_by_spread{};
  double lip_rounding_by_protrusion{};
  // The inner lip edges follow (1 - u^2)^p across the mouth (u = -1 .. 1 corner to corner):
  // p is the exponent plus its spread share minus its rounding share; a small p makes a
  // full, squarish opening, a larger one a narrow slit (spread lips).
  double lip_profile_exponent{};
  double lip_profile_spread{};
  double lip_profile_rounding{};
  // Protruded lips keep this share of max_opening open with the jaw closed (o, u, w).
  double protruded_opening{};
  // Of the opening, this share lies above the mouth line (the upper lip's part; the jaw
  // carries the lower lip down the rest).
  double upper_lip_opening_share{};
  double upper_lip_raise_range{};  // face units, at upper_lip_raise = 1
  // The corners follow the opening down by this share of it.
  double corner_drop{};
  // A tucked lower lip (f, v) comes up to this share of the upper teeth's height below the
  // upper lip, and thins by the next share.
  double tucked_lip_height{};
  double lower_lip_tuck_thinning{};
  // Lips thicken when protruded (upper, lower), thin when spread, and press thinner when
  // sealed (lip_closure = 1).
  double upper_lip_protrusion_thickening{};
  double lower_lip_protrusion_thickening{};
  double lip_spread_thinning{};
  double lip_press_thinning{};

  // A face drawn from a photograph (photo_face_painter.hpp), which the drawn face's
  // geometry above moves; absent for the drawn face.
  std::shared_ptr<const PhotoLook> photo;

  friend bool operator==(const FaceLook&, const FaceLook&) = default;
};

// Throws std::invalid_argument naming the first nonsensical size (non-positive widths,
// negative heights, lid_rest outside [0, 1), shrinking shares of 1 or more).
void validate(const FaceLook& look);

// The look of the data file's colours and proportions, which must name every part this
// FaceLook has: there is no default to fall back on. Throws std::invalid_argument naming
// the parts left out, an unknown part name, a colour that is not #rrggbb[aa], or (validate)
// a nonsensical size.
FaceLook look_from(const std::map<std::string, std::string>& colours, const std::map<std::string, double>& proportions);

// The look a face data file describes.
template <typename Face>
FaceLook look_of(const Face& face) {
  FaceLook look = look_from(face.look_colours(), face.look_proportions());
  if (face.photo()) look.photo = std::make_shared<const PhotoLook>(photo_look_from(*face.photo()));
  return look;
}

}  // namespace avspeech::display
