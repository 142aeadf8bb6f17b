// Reading a face file (data/faces/*.json, schema avspeech.v1.Face) into a FaceModel: the
// file's names and what it must give are checked here, its values by the model.
#include <stdexcept>
#include <string>

#include "avspeech/v1/face.pb.h"
#include "common/animation/face_model.hpp"
#include "common/data_files.hpp"
#include "common/proto_json.hpp"

namespace avspeech::animation {
namespace {

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw std::runtime_error("face " + source + ": " + what);
}

Pose to_pose(const v1::FacePose& p) {
  Pose out;
  out[PoseParam::jaw] = p.jaw();
  out[PoseParam::spread] = p.spread();
  out[PoseParam::protrusion] = p.protrusion();
  out[PoseParam::upper_lip_raise] = p.upper_lip_raise();
  out[PoseParam::lower_lip_tuck] = p.lower_lip_tuck();
  out[PoseParam::lip_closure] = p.lip_closure();
  out[PoseParam::mouth_corners] = p.mouth_corners();
  out[PoseParam::tongue] = p.tongue();
  out[PoseParam::teeth] = p.teeth();
  out[PoseParam::blink] = p.blink();
  out[PoseParam::brow_raise] = p.brow_raise();
  out[PoseParam::brow_furrow] = p.brow_furrow();
  out[PoseParam::head_yaw] = p.head_yaw();
  out[PoseParam::head_pitch] = p.head_pitch();
  out[PoseParam::head_roll] = p.head_roll();
  out[PoseParam::head_rise] = p.head_rise();
  out[PoseParam::gaze_yaw] = p.gaze_yaw();
  out[PoseParam::gaze_pitch] = p.gaze_pitch();
  return out;
}

const google::protobuf::FieldDescriptor& file_field(const MotionTunableField& f) {
  const auto* field = v1::MotionTunables::descriptor()->FindFieldByName(std::string(f.file_name));
  if (!field || field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE)
    throw std::logic_error("face.proto has no double motion." + std::string(f.file_name));
  return *field;
}

bool gives_every_tunable(const v1::MotionTunables& motion) {
  for (const MotionTunableField& f : motion_tunable_fields())
    if (!motion.GetReflection()->HasField(motion, &file_field(f))) return false;
  return true;
}

}  // namespace

FaceModel FaceModel::load(const std::filesystem::path& path, const std::filesystem::path& data_dir) {
  v1::Face face;
  load_json_message(path, face);
  // A face on a base: what it leaves out comes from the base face, itself perhaps on another.
  for (int depth = 0; !face.base().empty(); ++depth) {
    if (depth == 8) fail(path.string(), "its bases lead round in a circle (or deeper than 8)");
    if (face.base().find('/') != std::string::npos || face.base().find("..") != std::string::npos)
      fail(path.string(), "base \"" + face.base() + "\" is not a face name");
    v1::Face base;
    const auto beside = path.parent_path() / (face.base() + ".json");
    std::error_code ec;
    const auto base_path = std::filesystem::is_regular_file(beside, ec) ? beside : find_data_file("faces/" + face.base() + ".json", data_dir);
    load_json_message(base_path, base);
    // The base's picture is named from the base's own folder.
    if (base.has_photo() && !base.photo().image().empty() && std::filesystem::path(base.photo().image()).is_relative())
      base.mutable_photo()->set_image((base_path.parent_path() / base.photo().image()).lexically_normal().string());
    if (!face.visemes().empty()) base.clear_visemes();
    if (!face.expressions().empty()) base.clear_expressions();
    const std::string next_base = base.base();  // followed next, if any
    base.MergeFrom(face);  // maps merge key by key, set fields replace, lists append to cleared ones
    base.set_base(next_base);
    face = std::move(base);
  }
  if (!gives_every_tunable(face.motion())) {
    // The default face is the one home of every tunable's default: the file's own values
    // are merged over its. (The default face leaving one out is refused by the model.)
    v1::Face base;
    load_json_message(find_data_file("faces/default.json", data_dir), base);
    v1::MotionTunables motion = base.motion();
    motion.MergeFrom(face.motion());
    *face.mutable_motion() = std::move(motion);
  }
  if (face.has_photo() && !face.photo().image().empty() && std::filesystem::path(face.photo().image()).is_relative())
    face.mutable_photo()->set_image((path.parent_path() / face.photo().image()).lexically_normal().string());
  return from_proto(face, path.string());
}

std::filesystem::path FaceModel::find(const std::string& name_or_file, const std::filesystem::path& data_dir) {
  if (name_or_file.empty()) return find_data_file("faces/default.json", data_dir);
  if (name_or_file.find('/') != std::string::npos || name_or_file.ends_with(".json")) return name_or_file;
  return find_data_file("faces/" + name_or_file + ".json", data_dir);
}

FaceModel FaceModel::load_default(const std::filesystem::path& data_dir) {
  return load(find_data_file("faces/default.json", data_dir), data_dir);
}

FaceModel FaceModel::from_proto(const v1::Face& face, const std::string& source) {
  FaceParts m;
  m.name = face.name();
  std::array<bool, kVisemeCount> seen{};
  for (const auto& entry : face.visemes()) {
    const auto v = viseme_from_name(entry.viseme());
    if (!v)
      fail(source, "unknown viseme \"" + entry.viseme() +
                       "\" (expected one of sil PP FF TH DD kk CH SS nn RR aa E ih oh ou)");
    const auto i = static_cast<std::size_t>(*v);
    if (seen[i]) fail(source, "viseme " + entry.viseme() + " is given twice");
    seen[i] = true;
    m.visemes[i] = to_pose(entry.pose());
    if (!entry.has_lip_dominance() || !entry.has_jaw_dominance())
      fail(source, "viseme " + entry.viseme() + " needs lip_dominance and jaw_dominance");
    m.dominance[i] = {entry.lip_dominance(), entry.jaw_dominance()};
  }
  for (Viseme v : all_visemes())
    if (!seen[static_cast<std::size_t>(v)]) fail(source, "no pose for viseme " + std::string(viseme_name(v)));

  std::array<bool, kExpressionCount> seen_expression{};
  for (const auto& entry : face.expressions()) {
    const auto e = expression_from_name(entry.expression());
    if (!e)
      fail(source, "unknown expression \"" + entry.expression() +
                       "\" (expected one of neutral happy sad angry fearful disgusted surprised)");
    const auto i = static_cast<std::size_t>(*e);
    if (seen_expression[i]) fail(source, "expression " + entry.expression() + " is given twice");
    seen_expression[i] = true;
    m.expressions[i] = to_pose(entry.offset());
  }
  for (std::size_t i = 0; i < kExpressionCount; ++i)
    if (!seen_expression[i])
      fail(source, "no offsets for expression " + std::string(expression_name(static_cast<Expression>(i))));

  const auto& motion = face.motion();
  for (const MotionTunableField& f : motion_tunable_fields()) {
    const auto& field = file_field(f);
    if (motion.GetReflection()->HasField(motion, &field))
      m.tunables.*f.field = motion.GetReflection()->GetDouble(motion, &field) * f.file_unit;  // checked by the model
  }
  m.look_colours.insert(face.look().colours().begin(), face.look().colours().end());
  m.look_proportions.insert(face.look().proportions().begin(), face.look().proportions().end());
  if (face.has_photo()) {
    PhotoParts photo;
    if (face.photo().image().empty()) fail(source, "photo: no image");
    photo.image = face.photo().image();
    for (const auto& [name, contour] : face.photo().landmarks())
      photo.landmarks[name].assign(contour.xy().begin(), contour.xy().end());
    photo.pose = to_pose(face.photo().pose());
    if (face.photo().has_head_turn_share()) photo.head_turn_share = face.photo().head_turn_share();
    m.photo = std::move(photo);
  }
  return FaceModel(std::move(m), source);
}

}  // namespace avspeech::animation
