#pragma once
// What a face looks like, independent of what it says: proportions and colours as plain data
// with friendly defaults, so that a face data file can fill them in later.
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

  // ---- brows ----
  double brow_y = -0.115;        // above the eye centre (negative = up)
  double brow_width = 0.145;
  double brow_thickness = 0.027;
  double brow_raise_range = 0.035;
  double brow_furrow_range = 0.022;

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
};

// Throws std::invalid_argument naming the first nonsensical size (non-positive widths,
// negative heights, lid_rest outside [0, 1)).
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
