// Reading a face file (data/faces/*.json, schema avspeech.v1.Face) into a FaceModel: the
// file's names and what it must give are checked here, its values by the model.
#include <cmath>
#include <sstream>
#include <stdexcept>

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
  return out;
}

// An absent tunable keeps its default; a present one must be finite and in [lo, hi].
void tunable(bool has, double value, double scale, double lo, double hi, double& out, const char* name,
             const std::string& source) {
  if (!has) return;
  if (!std::isfinite(value) || value < lo || value > hi) {
    std::ostringstream s;
    s << "motion." << name << " = " << value << " is outside " << lo << ".." << hi;
    fail(source, s.str());
  }
  out = value * scale;
}

}  // namespace

FaceModel FaceModel::load(const std::filesystem::path& path) {
  v1::Face face;
  load_json_message(path, face);
  return from_proto(face, path.string());
}

FaceModel FaceModel::load_default(const std::filesystem::path& data_dir) {
  return load(find_data_file("faces/default.json", data_dir));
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

  const auto& t = face.motion();
  auto& o = m.tunables;
  constexpr double ms = 0.001;
  tunable(t.has_lip_spring_omega(), t.lip_spring_omega(), 1, 1, 10000, o.lip_spring_omega, "lip_spring_omega", source);
  tunable(t.has_jaw_spring_omega(), t.jaw_spring_omega(), 1, 1, 10000, o.jaw_spring_omega, "jaw_spring_omega", source);
  tunable(t.has_spring_lead(), t.spring_lead(), 1, 0, 10, o.spring_lead, "spring_lead", source);
  tunable(t.has_min_shape_ms(), t.min_shape_ms(), ms, 0, 1000, o.min_shape, "min_shape_ms", source);
  tunable(t.has_anticipation_ms(), t.anticipation_ms(), ms, 0, 1000, o.anticipation, "anticipation_ms", source);
  tunable(t.has_coarticulation_reach_ms(), t.coarticulation_reach_ms(), ms, 1, 1000, o.coarticulation_reach,
          "coarticulation_reach_ms", source);
  tunable(t.has_rounding_reach_ms(), t.rounding_reach_ms(), ms, 1, 1000, o.rounding_reach, "rounding_reach_ms",
          source);
  tunable(t.has_dominance_exponent(), t.dominance_exponent(), 1, 0.25, 4, o.dominance_exponent,
          "dominance_exponent", source);
  tunable(t.has_dominance_cutoff(), t.dominance_cutoff(), 1, 1, 20, o.dominance_cutoff, "dominance_cutoff", source);
  tunable(t.has_closure_ramp_ms(), t.closure_ramp_ms(), ms, 0, 1000, o.closure_ramp, "closure_ramp_ms", source);
  tunable(t.has_max_transition_ms(), t.max_transition_ms(), ms, 1, 10000, o.max_transition, "max_transition_ms",
          source);
  tunable(t.has_release_ramp_ms(), t.release_ramp_ms(), ms, 0, 1000, o.release_ramp, "release_ramp_ms", source);
  tunable(t.has_open_lip_closure(), t.open_lip_closure(), 1, 0, 1, o.open_lip_closure, "open_lip_closure", source);
  m.look_colours.insert(face.look().colours().begin(), face.look().colours().end());
  m.look_proportions.insert(face.look().proportions().begin(), face.look().proportions().end());
  return FaceModel(std::move(m), source);
}

}  // namespace avspeech::animation
