#pragma once
// The face's continuous parameters as one value type, with the arithmetic the motion models
// blend with. Speech moves the lip and jaw groups; blink, brows, head and gaze belong to the
// face around the mouth.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace avspeech::animation {

enum class PoseParam : std::uint8_t {
  jaw,              // 0 teeth together .. 1 widest speech opening
  spread,           // -1 fully rounded .. +1 fully spread
  protrusion,       // 0..1
  upper_lip_raise,  // 0..1
  lower_lip_tuck,   // 0..1: lower lip under the upper teeth (f, v)
  lip_closure,      // 0..1: lip seal regardless of jaw (p, b, m)
  mouth_corners,    // -1 frown .. +1 smile
  tongue,           // 0..1 visible
  teeth,            // 0..1 visible
  blink,            // 0 open .. 1 closed
  brow_raise,       // -1 lowered .. +1 raised
  brow_furrow,      // 0..1
  // The head and the eyes (the face's life, client/core/life/): -1..1 of the ranges below.
  head_yaw,    // turned to the face's own left (+) or right (-)
  head_pitch,  // raised (+) or lowered (-)
  head_roll,   // tilted towards the face's own left shoulder (+) or right (-)
  head_rise,   // moved up (+) or down (-), as breathing in lifts it
  gaze_yaw,    // the eyes in the head: to the face's own left (+) or right (-)
  gaze_pitch,  // up (+) or down (-)
};

inline constexpr std::size_t kPoseParamCount = 18;

// What -1..1 of the head and gaze parameters means: the units they are given and drawn in.
inline constexpr double kHeadYawRangeDeg = 25, kHeadPitchRangeDeg = 15, kHeadRollRangeDeg = 15;
inline constexpr double kHeadRiseRange = 0.05;  // face units (the head's half height is about 0.5)
inline constexpr double kGazeYawRangeDeg = 35, kGazePitchRangeDeg = 25;
// The range of a parameter in its own unit (degrees, face units), 1 for the others.
double param_unit_range(PoseParam p);
// "_deg", "_face_units" or "" (the others are shares of their range): for a column's name.
std::string_view param_unit_suffix(PoseParam p);

// Which dominance (lip or jaw) a parameter follows in coarticulation; `face` parameters are
// not moved by speech at all.
enum class ParamGroup : std::uint8_t { lips, jaw, face };

ParamGroup param_group(PoseParam p);
std::string_view param_name(PoseParam p);  // snake_case, as in face.proto
std::optional<PoseParam> param_from_name(std::string_view name);
double param_min(PoseParam p);  // -1 or 0
inline constexpr double param_max(PoseParam) { return 1.0; }

inline constexpr std::array<PoseParam, kPoseParamCount> all_params() {
  std::array<PoseParam, kPoseParamCount> all{};
  for (std::size_t i = 0; i < kPoseParamCount; ++i) all[i] = static_cast<PoseParam>(i);
  return all;
}

struct Pose {
  std::array<double, kPoseParamCount> values{};

  double& operator[](PoseParam p) { return values[static_cast<std::size_t>(p)]; }
  double operator[](PoseParam p) const { return values[static_cast<std::size_t>(p)]; }

  Pose& operator+=(const Pose& o) {
    for (std::size_t i = 0; i < kPoseParamCount; ++i) values[i] += o.values[i];
    return *this;
  }
  Pose& operator-=(const Pose& o) {
    for (std::size_t i = 0; i < kPoseParamCount; ++i) values[i] -= o.values[i];
    return *this;
  }
  Pose& operator*=(double k) {
    for (auto& v : values) v *= k;
    return *this;
  }
  friend Pose operator+(Pose a, const Pose& b) { return a += b; }
  friend Pose operator-(Pose a, const Pose& b) { return a -= b; }
  friend Pose operator*(Pose a, double k) { return a *= k; }
  friend Pose operator*(double k, Pose a) { return a *= k; }
  friend bool operator==(const Pose&, const Pose&) = default;

  // Each parameter inside its range.
  Pose clamped() const;
  // Largest absolute difference over all parameters.
  double distance(const Pose& o) const;
};

// a + (b - a) * t, per parameter (t is not clamped).
Pose lerp(const Pose& a, const Pose& b, double t);

// The patent's cosine ease: s0 + (s - s0) * (1 - cos(pi t)) / 2, t clamped to [0, 1].
double cosine_ease(double t);
Pose cosine_blend(const Pose& s0, const Pose& s, double t);

}  // namespace avspeech::animation
