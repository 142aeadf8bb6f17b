#pragma once
// What a face looks like, independent of what it says: colours, proportions and the
// coefficients by which the features follow the pose, as plain data with friendly defaults,
// filled in from a face data file by name (face.proto's FaceLook; data/faces/default.json
// writes them all out).
//
// Geometry is in face units: 1.0 is the height of the head outline (crown to chin at rest),
// the origin is the centre of the head, +x to the viewer's right, +y down (as on screen).
// Horizontal feature positions are distances from the centre line (eyes, brows, cheeks are
// mirrored).
#include <cstdint>
#include <map>
#include <string>

namespace avspeech::display {

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
  friend bool operator==(const Rgba&, const Rgba&) = default;
};

struct FaceLook {
  // ---- colours ----
  Rgba background{226, 236, 242};
  Rgba skin{246, 208, 178};
  Rgba skin_shadow{226, 178, 148};  // neck, ears, nose shading
  Rgba ear_inner{212, 156, 130};
  Rgba blush{242, 132, 128, 70};    // centre of the cheek gradient; fades to transparent
  Rgba hair{92, 60, 44};
  Rgba shirt{72, 150, 140};
  Rgba eye_white{252, 252, 250};
  Rgba iris{70, 122, 176};
  Rgba pupil{28, 30, 38};
  Rgba eye_highlight{255, 255, 255};
  Rgba lid{236, 190, 162};
  Rgba lash{58, 40, 34};
  Rgba brow{90, 60, 44};
  Rgba nose{206, 150, 122};
  Rgba upper_lip{194, 100, 104};
  Rgba lower_lip{214, 122, 122};
  Rgba lip_line{150, 66, 72};       // where closed lips meet; darker than the lips
  Rgba cavity{74, 20, 32};
  Rgba teeth{242, 238, 226};
  Rgba tongue{222, 96, 112};

  // ---- framing ----
  // The region of face units that is fitted (aspect preserved, centred) into the output.
  double view_top = -0.62;
  double view_bottom = 0.78;
  double view_half_width = 0.60;

  // ---- head ----
  double head_half_width = 0.385;
  double chin_taper = 0.16;      // how much narrower the lower half gets towards the chin
  double chin_drop = 0.04;       // how far the chin moves down at jaw = 1
  double hairline = -0.31;       // hairline height at the centre of the forehead
  double hair_volume = 0.035;    // hair beyond the head outline
  double ear_y = 0.02;
  double ear_half_width = 0.05;
  double ear_half_height = 0.085;
  double neck_half_width = 0.115;
  double shoulders_y = 0.64;     // top of the shirt

  // ---- eyes ----
  double eye_y = -0.03;
  double eye_dx = 0.155;         // centre line to eye centre
  double eye_width = 0.138;
  double eye_height = 0.084;
  double iris_radius = 0.035;
  double pupil_radius = 0.016;
  double lid_rest = 0.10;        // share of the eye the upper lid covers when open
  double lash_width = 0.0085;
  double eye_tilt = 0.007;       // how much higher the outer corners are than the inner ones

  // ---- brows ----
  double brow_y = -0.115;        // above the eye centre (negative = up)
  double brow_width = 0.145;
  double brow_thickness = 0.027;
  double brow_raise_range = 0.035;
  double brow_furrow_range = 0.022;
  double brow_arch = 0.017;      // the arch's height above the line between the brow's ends
  double brow_arch_raise = 0.008;  // ... and how much higher it gets at brow_raise = +1
  double brow_furrow_pull = 0.012;  // the inner end's move towards the nose at brow_furrow = 1

  // ---- nose ----
  double nose_y = 0.125;
  double nose_width = 0.078;

  // ---- mouth (at rest, spread 0) ----
  double mouth_y = 0.275;
  double mouth_width = 0.23;
  double upper_lip_thickness = 0.030;
  double lower_lip_thickness = 0.040;
  double max_opening = 0.135;    // inner lip gap at jaw = 1
  double tooth_height = 0.030;   // visible upper incisors at teeth = 1
  double lower_tooth_height = 0.018;
  double teeth_width = 0.165;    // width of the visible front teeth arch
  double corner_range = 0.024;   // corner lift at mouth_corners = +1

  // ---- how the mouth's shape follows the pose (shares, unless in face units) ----
  // The mouth's outer width grows by this share at spread +1 and shrinks by the next at
  // spread -1 (rounded lips gather); protrusion and an open jaw narrow it further.
  double mouth_spread_widening = 0.24;
  double mouth_rounding_narrowing = 0.36;
  double mouth_protrusion_narrowing = 0.18;
  double mouth_jaw_narrowing = 0.05;
  // The opening's half-width as a share of the mouth's, and how much rounding narrows it.
  double mouth_inner_width = 0.90;
  double mouth_rounded_inner_narrowing = 0.40;
  // How round the inner lips are: this much of a rounded spread (-1) and of protrusion.
  double lip_rounding_by_spread = 0.7;
  double lip_rounding_by_protrusion = 0.5;
  // The inner lip edges follow (1 - u^2)^p across the mouth (u = -1 .. 1 corner to corner):
  // p is the exponent plus its spread share minus its rounding share; a small p makes a
  // full, squarish opening, a larger one a narrow slit (spread lips).
  double lip_profile_exponent = 0.55;
  double lip_profile_spread = 0.35;
  double lip_profile_rounding = 0.10;
  // Protruded lips keep this share of max_opening open with the jaw closed (o, u, w).
  double protruded_opening = 0.10;
  // Of the opening, this share lies above the mouth line (the upper lip moves a little; the
  // jaw carries the lower lip down the rest).
  double upper_lip_opening_share = 0.22;
  double upper_lip_raise_range = 0.016;  // face units, at upper_lip_raise = 1
  // The corners follow the opening down by this share of it.
  double corner_drop = 0.35;
  // A tucked lower lip (f, v) comes up to this share of the upper teeth's height below the
  // upper lip, and thins by the next share.
  double tucked_lip_height = 0.42;
  double lower_lip_tuck_thinning = 0.40;
  // Lips thicken when protruded (upper, lower), thin when spread, and press thinner when
  // sealed (lip_closure = 1).
  double upper_lip_protrusion_thickening = 0.5;
  double lower_lip_protrusion_thickening = 0.45;
  double lip_spread_thinning = 0.2;
  double lip_press_thinning = 0.12;

  friend bool operator==(const FaceLook&, const FaceLook&) = default;
};

// Throws std::invalid_argument naming the first nonsensical size (non-positive widths,
// negative heights, lid_rest outside [0, 1), shrinking shares of 1 or more).
void validate(const FaceLook& look);

// The defaults with the data file's colours and proportions over them. Throws
// std::invalid_argument for an unknown part name or a colour that is not #rrggbb[aa].
FaceLook look_from(const std::map<std::string, std::string>& colours, const std::map<std::string, double>& proportions);

// The look a face data file describes.
template <typename Face>
FaceLook look_of(const Face& face) {
  return look_from(face.look_colours(), face.look_proportions());
}

}  // namespace avspeech::display
