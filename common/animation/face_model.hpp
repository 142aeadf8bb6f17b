#pragma once
// A face: the pose and dominance of each viseme, the pose offset of each expression, the
// motion tunables and the look, as a face file gives them (data/faces/*.json, schema
// avspeech.v1.Face, read by face_file.cpp).
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/animation/pose.hpp"
#include "common/viseme.hpp"

namespace avspeech::v1 {
class Face;
}

namespace avspeech::animation {

enum class Expression : std::uint8_t { neutral, happy, sad, angry, fearful, disgusted, surprised };
inline constexpr std::size_t kExpressionCount = 7;
std::string_view expression_name(Expression e);
std::optional<Expression> expression_from_name(std::string_view name);

}  // namespace avspeech::animation

namespace avspeech {

// An expression and how strongly it shows: what SetExpression or an emotion mark says.
struct EmotionSetting {
  animation::Expression expression = animation::Expression::neutral;
  double intensity = 0;  // 0..1
};

}  // namespace avspeech

namespace avspeech::animation {

struct Dominance {
  double lips = 0.5;
  double jaw = 0.5;
  double of(ParamGroup g) const { return g == ParamGroup::jaw ? jaw : lips; }
};

// Times in seconds, rates in rad/s. The values come from the face file, and what a face
// file leaves out from the default face (data/faces/default.json, which gives every one);
// face.proto says what each one means. No value lives here: a tunable nothing set stays
// kUnset, which FaceModel refuses.
struct MotionTunables {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();
  double lip_spring_omega = kUnset;
  double jaw_spring_omega = kUnset;
  double spring_lead = kUnset;
  double min_shape = kUnset;
  double anticipation = kUnset;
  double coarticulation_reach = kUnset;
  double rounding_reach = kUnset;
  double dominance_exponent = kUnset;
  double dominance_cutoff = kUnset;
  double closure_ramp = kUnset;
  double max_transition = kUnset;
  double release_ramp = kUnset;
  double open_lip_closure = kUnset;
  double blink_interval = kUnset;       // one blink in each interval of this length ...
  double blink_jitter = kUnset;         // ... at a moment within its first blink_jitter
  double blink_length = kUnset;
  double question_brow_ramp = kUnset;   // brows rise over this and fall as the question ends
  double question_brow_raise = kUnset;  // how far (brow_raise) on a question
  // The face's life (client/core/life/): the head, the gaze and where blinks fall. Angles
  // in degrees; face.proto says what each one does.
  double head_f0_pitch = kUnset;
  double prosody_smoothing = kUnset;
  double nod = kUnset;
  double nod_length = kUnset;
  double nod_min_rise = kUnset;
  double nod_min_gap = kUnset;
  double question_raise = kUnset;
  double question_tilt = kUnset;
  double settle = kUnset;
  double settle_length = kUnset;
  double idle_drift = kUnset;
  double idle_drift_period = kUnset;
  double breath_rise = kUnset;
  double breath_lead = kUnset;
  double breath_pause = kUnset;
  double breath_period = kUnset;
  double look_head_share = kUnset;
  double gesture_nod = kUnset;
  double gesture_shake = kUnset;
  double gesture_length = kUnset;
  double phrase_yaw = kUnset;
  double gaze_fixation = kUnset;
  double gaze_fixation_jitter = kUnset;
  double gaze_wander = kUnset;
  double saccade_length = kUnset;
  double aversion = kUnset;
  double aversion_length = kUnset;
  double gaze_return = kUnset;
  double blink_pause = kUnset;
  double blink_pause_share = kUnset;
  double blink_close_share = kUnset;
  double spring_omega(ParamGroup g) const { return g == ParamGroup::jaw ? jaw_spring_omega : lip_spring_omega; }
};

// One tunable as the face file names and bounds it (face.proto's MotionTunables): the one
// list that the face file's reader, the face text and FaceModel's checks share.
struct MotionTunableField {
  std::string_view name;       // the member of MotionTunables, and its key in the face text
  std::string_view file_name;  // its field in the face file
  double MotionTunables::*field;
  double file_unit;            // the member is the file's value times this (0.001 for a _ms field)
  double lowest, highest;      // the file's value must lie in [lowest, highest]
};
std::span<const MotionTunableField> motion_tunable_fields();

// A photo face's picture and where its features are (face.proto's PhotoLook). The display
// checks the landmarks and builds its mesh from them (client/display/photo_look.hpp).
struct PhotoParts {
  std::string image;  // the picture's file, absolute (as the face file names it, from its folder)
  std::map<std::string, std::vector<double>> landmarks;  // by name: x0, y0, x1, y1, ... in its pixels
  Pose pose;                                             // the mouth and lids it shows
  double head_turn_share = 1;                            // of the head's turn it takes
  friend bool operator==(const PhotoParts&, const PhotoParts&) = default;
};

// A face's content as its data file gives it, before its values are checked.
struct FaceParts {
  std::string name;
  std::array<Pose, kVisemeCount> visemes{};
  std::array<Dominance, kVisemeCount> dominance{};
  std::array<Pose, kExpressionCount> expressions{};  // offsets, added to a pose
  MotionTunables tunables;
  std::map<std::string, std::string> look_colours;
  std::map<std::string, double> look_proportions;
  std::optional<PhotoParts> photo;
};

class FaceModel {
 public:
  // Throws std::runtime_error naming `source` and what is wrong: a viseme pose outside the
  // parameter ranges, an expression offset outside -2..2, a dominance outside (0, 1], a
  // motion tunable unset or outside its bounds, a blink longer than its interval allows.
  FaceModel(FaceParts parts, const std::string& source);

  // Reading the data file (face_file.cpp, which needs protobuf; the model itself does not).
  // The motion tunables the file leaves out come from the default face, found in `data_dir`
  // as find_data_file finds it (read only when the file leaves one out).
  // Throws std::runtime_error naming the file and what is wrong: not JSON of the schema, a
  // viseme or expression missing, unknown or repeated, a value out of range.
  static FaceModel load(const std::filesystem::path& path, const std::filesystem::path& data_dir = {});
  // data/faces/default.json, found as find_data_file does (explicit dir, $AVSPEECH_DATA, ...).
  static FaceModel load_default(const std::filesystem::path& data_dir = {});
  // The file of a face given by name ("photo": faces/photo.json, found as find_data_file
  // does) or as a file (a path with a slash, or a name ending in .json); "" is the default face.
  static std::filesystem::path find(const std::string& name_or_file, const std::filesystem::path& data_dir = {});
  // Same checks as load(), but every motion tunable must be in `face` itself; `source` names
  // the face in error messages.
  static FaceModel from_proto(const v1::Face& face, const std::string& source);

  const std::string& name() const { return parts_.name; }
  const Pose& viseme_pose(Viseme v) const { return parts_.visemes[static_cast<std::size_t>(v)]; }
  const Dominance& dominance(Viseme v) const { return parts_.dominance[static_cast<std::size_t>(v)]; }
  const Pose& rest() const { return viseme_pose(Viseme::sil); }
  const Pose& expression_offset(Expression e) const { return parts_.expressions[static_cast<std::size_t>(e)]; }
  const MotionTunables& tunables() const { return parts_.tunables; }
  MotionTunables& tunables() { return parts_.tunables; }

  // The look, as the data file gives it: colours ("#rrggbb[aa]") and proportions by part
  // name. The display turns them into its drawing's FaceLook.
  const std::map<std::string, std::string>& look_colours() const { return parts_.look_colours; }
  const std::map<std::string, double>& look_proportions() const { return parts_.look_proportions; }
  // Present for a face drawn from a photograph.
  const std::optional<PhotoParts>& photo() const { return parts_.photo; }

  // pose + offset(e) * intensity, clamped to the parameter ranges.
  Pose with_expression(const Pose& pose, Expression e, double intensity) const;

 private:
  FaceParts parts_;
};

}  // namespace avspeech::animation
