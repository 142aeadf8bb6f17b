#include "client/display/face_look.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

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
  positive(look.head_depth, "head_depth");
  positive(look.eyeball_radius, "eyeball_radius");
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
  // Shares by which something shrinks: at 1 or more it would vanish or turn inside out.
  auto share = [](double v, const char* name) {
    if (!(v >= 0 && v < 1)) throw std::invalid_argument(std::string("face look: ") + name + " must lie in [0, 1), got " + std::to_string(v));
  };
  share(look.mouth_rounding_narrowing, "mouth_rounding_narrowing");
  share(look.mouth_protrusion_narrowing, "mouth_protrusion_narrowing");
  share(look.mouth_jaw_narrowing, "mouth_jaw_narrowing");
  share(look.lower_lip_tuck_thinning, "lower_lip_tuck_thinning");
  share(look.lip_spread_thinning, "lip_spread_thinning");
  share(look.lip_press_thinning, "lip_press_thinning");
  positive(look.mouth_inner_width - look.mouth_rounded_inner_narrowing, "mouth_inner_width - mouth_rounded_inner_narrowing");
  positive(look.lip_profile_exponent - look.lip_profile_rounding, "lip_profile_exponent - lip_profile_rounding");
  if (look.upper_lip_opening_share < 0 || look.upper_lip_opening_share > 1)
    throw std::invalid_argument("face look: upper_lip_opening_share must lie in [0, 1]");
}

namespace {

struct ColourField { const char* name; Rgba FaceLook::*member; };
struct ProportionField { const char* name; double FaceLook::*member; };

constexpr ColourField kColours[] = {
    {"background", &FaceLook::background},
    {"skin", &FaceLook::skin},
    {"skin_shadow", &FaceLook::skin_shadow},
    {"ear_inner", &FaceLook::ear_inner},
    {"blush", &FaceLook::blush},
    {"hair", &FaceLook::hair},
    {"shirt", &FaceLook::shirt},
    {"eye_white", &FaceLook::eye_white},
    {"iris", &FaceLook::iris},
    {"pupil", &FaceLook::pupil},
    {"eye_highlight", &FaceLook::eye_highlight},
    {"lid", &FaceLook::lid},
    {"lash", &FaceLook::lash},
    {"brow", &FaceLook::brow},
    {"nose", &FaceLook::nose},
    {"upper_lip", &FaceLook::upper_lip},
    {"lower_lip", &FaceLook::lower_lip},
    {"lip_line", &FaceLook::lip_line},
    {"cavity", &FaceLook::cavity},
    {"teeth", &FaceLook::teeth},
    {"tongue", &FaceLook::tongue},
};
constexpr ProportionField kProportions[] = {
    {"view_top", &FaceLook::view_top},
    {"view_bottom", &FaceLook::view_bottom},
    {"view_half_width", &FaceLook::view_half_width},
    {"head_half_width", &FaceLook::head_half_width},
    {"chin_taper", &FaceLook::chin_taper},
    {"chin_drop", &FaceLook::chin_drop},
    {"hairline", &FaceLook::hairline},
    {"hair_volume", &FaceLook::hair_volume},
    {"ear_y", &FaceLook::ear_y},
    {"ear_half_width", &FaceLook::ear_half_width},
    {"ear_half_height", &FaceLook::ear_half_height},
    {"neck_half_width", &FaceLook::neck_half_width},
    {"shoulders_y", &FaceLook::shoulders_y},
    {"eye_y", &FaceLook::eye_y},
    {"eye_dx", &FaceLook::eye_dx},
    {"eye_width", &FaceLook::eye_width},
    {"eye_height", &FaceLook::eye_height},
    {"iris_radius", &FaceLook::iris_radius},
    {"pupil_radius", &FaceLook::pupil_radius},
    {"lid_rest", &FaceLook::lid_rest},
    {"lash_width", &FaceLook::lash_width},
    {"eye_tilt", &FaceLook::eye_tilt},
    {"brow_y", &FaceLook::brow_y},
    {"brow_width", &FaceLook::brow_width},
    {"brow_thickness", &FaceLook::brow_thickness},
    {"brow_raise_range", &FaceLook::brow_raise_range},
    {"brow_furrow_range", &FaceLook::brow_furrow_range},
    {"brow_arch", &FaceLook::brow_arch},
    {"brow_arch_raise", &FaceLook::brow_arch_raise},
    {"brow_furrow_pull", &FaceLook::brow_furrow_pull},
    {"nose_y", &FaceLook::nose_y},
    {"nose_width", &FaceLook::nose_width},
    {"mouth_y", &FaceLook::mouth_y},
    {"head_depth", &FaceLook::head_depth},
    {"nose_depth", &FaceLook::nose_depth},
    {"neck_pivot_y", &FaceLook::neck_pivot_y},
    {"eyeball_radius", &FaceLook::eyeball_radius},
    {"mouth_width", &FaceLook::mouth_width},
    {"upper_lip_thickness", &FaceLook::upper_lip_thickness},
    {"lower_lip_thickness", &FaceLook::lower_lip_thickness},
    {"max_opening", &FaceLook::max_opening},
    {"tooth_height", &FaceLook::tooth_height},
    {"lower_tooth_height", &FaceLook::lower_tooth_height},
    {"teeth_width", &FaceLook::teeth_width},
    {"corner_range", &FaceLook::corner_range},
    {"mouth_spread_widening", &FaceLook::mouth_spread_widening},
    {"mouth_rounding_narrowing", &FaceLook::mouth_rounding_narrowing},
    {"mouth_protrusion_narrowing", &FaceLook::mouth_protrusion_narrowing},
    {"mouth_jaw_narrowing", &FaceLook::mouth_jaw_narrowing},
    {"mouth_inner_width", &FaceLook::mouth_inner_width},
    {"mouth_rounded_inner_narrowing", &FaceLook::mouth_rounded_inner_narrowing},
    {"lip_rounding_by_spread", &FaceLook::lip_rounding_by_spread},
    {"lip_rounding_by_protrusion", &FaceLook::lip_rounding_by_protrusion},
    {"lip_profile_exponent", &FaceLook::lip_profile_exponent},
    {"lip_profile_spread", &FaceLook::lip_profile_spread},
    {"lip_profile_rounding", &FaceLook::lip_profile_rounding},
    {"protruded_opening", &FaceLook::protruded_opening},
    {"upper_lip_opening_share", &FaceLook::upper_lip_opening_share},
    {"upper_lip_raise_range", &FaceLook::upper_lip_raise_range},
    {"corner_drop", &FaceLook::corner_drop},
    {"tucked_lip_height", &FaceLook::tucked_lip_height},
    {"lower_lip_tuck_thinning", &FaceLook::lower_lip_tuck_thinning},
    {"upper_lip_protrusion_thickening", &FaceLook::upper_lip_protrusion_thickening},
    {"lower_lip_protrusion_thickening", &FaceLook::lower_lip_protrusion_thickening},
    {"lip_spread_thinning", &FaceLook::lip_spread_thinning},
    {"lip_press_thinning", &FaceLook::lip_press_thinning},
};

Rgba parse_colour(const std::string& name, const std::string& text) {
  const auto bad = [&] { return std::invalid_argument("face look: colour " + name + " = \"" + text + "\" is not #rrggbb or #rrggbbaa"); };
  if ((text.size() != 7 && text.size() != 9) || text[0] != '#') throw bad();
  std::uint8_t v[4] = {0, 0, 0, 255};
  for (std::size_t i = 0; i * 2 + 1 < text.size(); ++i) {
    const std::string byte = text.substr(1 + i * 2, 2);
    if (byte.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) throw bad();
    v[i] = static_cast<std::uint8_t>(std::stoi(byte, nullptr, 16));
  }
  return {v[0], v[1], v[2], v[3]};
}

// Sets the field of each name in `table` from `given` (through `set`); throws for a name
// `given` has that the table does not, and returns the table's names that `given` leaves out.
template <typename Field, std::size_t N, typename Value, typename Set>
std::vector<std::string> fill(const Field (&table)[N], const std::map<std::string, Value>& given, const char* kind,
                              Set set) {
  // (named, not bound: clang 14, emscripten's, captures no structured binding)
  for (const auto& entry : given) {
    const std::string& name = entry.first;
    if (std::none_of(std::begin(table), std::end(table), [&](const Field& f) { return name == f.name; }))
      throw std::invalid_argument(std::string("face look: unknown ") + kind + " \"" + name + "\"");
  }
  std::vector<std::string> missing;
  for (const Field& f : table) {
    const auto value = given.find(f.name);
    if (value == given.end())
      missing.push_back(f.name);
    else
      set(f, value->second);
  }
  return missing;
}

// "missing colour \"skin\"", "missing proportions \"eye_y\", \"eye_dx\"".
std::string missing_text(const char* kind, const std::vector<std::string>& names) {
  std::string text = std::string("missing ") + kind + (names.size() > 1 ? "s" : "");
  for (std::size_t i = 0; i < names.size(); ++i) text += (i ? ", \"" : " \"") + names[i] + "\"";
  return text;
}

}  // namespace

FaceLook look_from(const std::map<std::string, std::string>& colours, const std::map<std::string, double>& proportions) {
  FaceLook look;
  const auto missing_colours = fill(kColours, colours, "colour", [&](const ColourField& f, const std::string& text) {
    look.*(f.member) = parse_colour(f.name, text);
  });
  const auto missing_proportions =
      fill(kProportions, proportions, "proportion", [&](const ProportionField& f, double value) { look.*(f.member) = value; });
  if (!missing_colours.empty() || !missing_proportions.empty()) {
    std::string text = "face look: ";
    if (!missing_colours.empty()) text += missing_text("colour", missing_colours);
    if (!missing_colours.empty() && !missing_proportions.empty()) text += "; ";
    if (!missing_proportions.empty()) text += missing_text("proportion", missing_proportions);
    throw std::invalid_argument(text);
  }
  validate(look);
  return look;
}

}  // namespace avspeech::display
