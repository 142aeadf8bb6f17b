#include "common/animation/face_model.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace avspeech::animation {
namespace {

constexpr std::array<std::string_view, kExpressionCount> kExpressionNames = {
    "neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised"};

// The bounds keep each model's arithmetic defined (no division by a zero reach, no blink
// slot of zero length), not the face plausible.
constexpr double ms = 0.001;
constexpr std::array<MotionTunableField, 49> kMotionTunableFields{{
    {"lip_spring_omega", "lip_spring_omega", &MotionTunables::lip_spring_omega, 1, 1, 10000},
    {"jaw_spring_omega", "jaw_spring_omega", &MotionTunables::jaw_spring_omega, 1, 1, 10000},
    {"spring_lead", "spring_lead", &MotionTunables::spring_lead, 1, 0, 10},
    {"min_shape", "min_shape_ms", &MotionTunables::min_shape, ms, 0, 1000},
    {"anticipation", "anticipation_ms", &MotionTunables::anticipation, ms, 0, 1000},
    {"coarticulation_reach", "coarticulation_reach_ms", &MotionTunables::coarticulation_reach, ms, 1, 1000},
    {"rounding_reach", "rounding_reach_ms", &MotionTunables::rounding_reach, ms, 1, 1000},
    {"dominance_exponent", "dominance_exponent", &MotionTunables::dominance_exponent, 1, 0.25, 4},
    {"dominance_cutoff", "dominance_cutoff", &MotionTunables::dominance_cutoff, 1, 1, 20},
    {"closure_ramp", "closure_ramp_ms", &MotionTunables::closure_ramp, ms, 0, 1000},
    {"max_transition", "max_transition_ms", &MotionTunables::max_transition, ms, 1, 10000},
    {"release_ramp", "release_ramp_ms", &MotionTunables::release_ramp, ms, 0, 1000},
    {"open_lip_closure", "open_lip_closure", &MotionTunables::open_lip_closure, 1, 0, 1},
    {"blink_interval", "blink_interval_ms", &MotionTunables::blink_interval, ms, 100, 600000},
    {"blink_jitter", "blink_jitter_ms", &MotionTunables::blink_jitter, ms, 0, 600000},
    {"blink_length", "blink_length_ms", &MotionTunables::blink_length, ms, 1, 10000},
    {"question_brow_ramp", "question_brow_ramp_ms", &MotionTunables::question_brow_ramp, ms, 1, 10000},
    {"question_brow_raise", "question_brow_raise", &MotionTunables::question_brow_raise, 1, 0, 1},
    {"head_f0_pitch", "head_f0_pitch_deg_per_semitone", &MotionTunables::head_f0_pitch, 1, 0, 5},
    {"prosody_smoothing", "prosody_smoothing_ms", &MotionTunables::prosody_smoothing, ms, 1, 2000},
    {"nod", "nod_deg", &MotionTunables::nod, 1, 0, 15},
    {"nod_length", "nod_ms", &MotionTunables::nod_length, ms, 50, 2000},
    {"nod_min_rise", "nod_min_rise_semitones", &MotionTunables::nod_min_rise, 1, 0, 24},
    {"nod_min_gap", "nod_min_gap_ms", &MotionTunables::nod_min_gap, ms, 0, 10000},
    {"question_raise", "question_raise_deg", &MotionTunables::question_raise, 1, 0, 15},
    {"question_tilt", "question_tilt_deg", &MotionTunables::question_tilt, 1, 0, 15},
    {"settle", "settle_deg", &MotionTunables::settle, 1, 0, 15},
    {"settle_length", "settle_ms", &MotionTunables::settle_length, ms, 1, 5000},
    {"idle_drift", "idle_drift_deg", &MotionTunables::idle_drift, 1, 0, 10},
    {"idle_drift_period", "idle_drift_period_ms", &MotionTunables::idle_drift_period, ms, 500, 60000},
    {"breath_rise", "breath_rise", &MotionTunables::breath_rise, 1, 0, 1},
    {"breath_lead", "breath_lead_ms", &MotionTunables::breath_lead, ms, 1, 5000},
    {"breath_pause", "breath_pause_ms", &MotionTunables::breath_pause, ms, 1, 10000},
    {"breath_period", "breath_period_ms", &MotionTunables::breath_period, ms, 500, 60000},
    {"look_head_share", "look_head_share", &MotionTunables::look_head_share, 1, 0, 1},
    {"gesture_nod", "gesture_nod_deg", &MotionTunables::gesture_nod, 1, 0, 30},
    {"gesture_shake", "gesture_shake_deg", &MotionTunables::gesture_shake, 1, 0, 30},
    {"gesture_length", "gesture_ms", &MotionTunables::gesture_length, ms, 50, 5000},
    {"phrase_yaw", "phrase_yaw_deg", &MotionTunables::phrase_yaw, 1, 0, 25},
    {"gaze_fixation", "gaze_fixation_ms", &MotionTunables::gaze_fixation, ms, 50, 60000},
    {"gaze_fixation_jitter", "gaze_fixation_jitter", &MotionTunables::gaze_fixation_jitter, 1, 0, 1},
    {"gaze_wander", "gaze_wander_deg", &MotionTunables::gaze_wander, 1, 0, 35},
    {"saccade_length", "saccade_ms", &MotionTunables::saccade_length, ms, 1, 500},
    {"aversion", "aversion_deg", &MotionTunables::aversion, 1, 0, 35},
    {"aversion_length", "aversion_ms", &MotionTunables::aversion_length, ms, 0, 60000},
    {"gaze_return", "return_ms", &MotionTunables::gaze_return, ms, 0, 60000},
    {"blink_pause", "blink_pause_ms", &MotionTunables::blink_pause, ms, 1, 10000},
    {"blink_pause_share", "blink_pause_share", &MotionTunables::blink_pause_share, 1, 0, 1},
    {"blink_close_share", "blink_close_share", &MotionTunables::blink_close_share, 1, 0.05, 0.95},
}};

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw std::runtime_error("face " + source + ": " + what);
}

void check_tunables(const MotionTunables& tunables, const std::string& source) {
  for (const MotionTunableField& f : kMotionTunableFields) {
    const double value = tunables.*f.field;
    const std::string name = "motion." + std::string(f.file_name);
    if (std::isnan(value)) fail(source, name + " is not given (the default face gives every motion tunable)");
    if (!(value >= f.lowest * f.file_unit && value <= f.highest * f.file_unit)) {
      std::ostringstream s;
      s << name << " = " << value / f.file_unit << " is outside " << f.lowest << ".." << f.highest;
      fail(source, s.str());
    }
  }
  // One blink per interval, over before the next interval's may begin (the blink looks back
  // one interval only).
  if (tunables.blink_jitter + tunables.blink_length > tunables.blink_interval)
    fail(source, "motion.blink_jitter_ms + blink_length_ms must not exceed blink_interval_ms");
}

// Viseme poses must lie in the parameter ranges; expression offsets in -2..2.
void check_pose(const Pose& pose, bool offset, const std::string& source, const std::string& what) {
  for (PoseParam p : all_params()) {
    const double v = pose[p];
    const double lo = offset ? -2.0 : param_min(p);
    const double hi = offset ? 2.0 : param_max(p);
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream s;
      s << what << ": " << param_name(p) << " = " << v << " is outside " << lo << ".." << hi;
      fail(source, s.str());
    }
  }
}

}  // namespace

std::span<const MotionTunableField> motion_tunable_fields() { return kMotionTunableFields; }

std::string_view expression_name(Expression e) { return kExpressionNames.at(static_cast<std::size_t>(e)); }

std::optional<Expression> expression_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kExpressionNames.size(); ++i)
    if (kExpressionNames[i] == name) return static_cast<Expression>(i);
  return std::nullopt;
}

FaceModel::FaceModel(FaceParts parts, const std::string& source) : parts_(std::move(parts)) {
  for (Viseme v : all_visemes()) {
    const auto i = static_cast<std::size_t>(v);
    const std::string what = "viseme " + std::string(viseme_name(v));
    check_pose(parts_.visemes[i], false, source, what);
    for (double d : {parts_.dominance[i].lips, parts_.dominance[i].jaw})
      if (!std::isfinite(d) || d <= 0 || d > 1)
        fail(source, what + ": dominance must be in (0, 1], not " + std::to_string(d));
  }
  for (std::size_t i = 0; i < kExpressionCount; ++i)
    check_pose(parts_.expressions[i], true, source, "expression " + std::string(kExpressionNames[i]));
  check_tunables(parts_.tunables, source);
  if (parts_.photo) {
    check_pose(parts_.photo->pose, false, source, "photo pose");
    if (!(parts_.photo->head_turn_share > 0 && parts_.photo->head_turn_share <= 1))
      fail(source, "photo head_turn_share must be in (0, 1]");
    for (const auto& [name, xy] : parts_.photo->landmarks)
      if (xy.size() % 2 != 0) fail(source, "photo landmark " + name + ": an odd count of coordinates");
  }
}

Pose FaceModel::with_expression(const Pose& pose, Expression e, double intensity) const {
  return (pose + expression_offset(e) * intensity).clamped();
}

}  // namespace avspeech::animation
