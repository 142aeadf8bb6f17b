#include "common/animation/face_model.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace avspeech::animation {
namespace {

constexpr std::array<std::string_view, kExpressionCount> kExpressionNames = {
    "neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised"};

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw std::runtime_error("face " + source + ": " + what);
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
}

Pose FaceModel::with_expression(const Pose& pose, Expression e, double intensity) const {
  return (pose + expression_offset(e) * intensity).clamped();
}

}  // namespace avspeech::animation
