#include "common/animation/face_text.hpp"

#include <array>
#include <cstdio>
#include <filesystem>
#include <locale>
#include <sstream>
#include <stdexcept>

namespace avspeech::animation {
namespace {

// %.17g: the shortest form that reads back as the same double.
std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

void pose_lines(std::string& out, std::string_view prefix, std::string_view owner, const Pose& pose) {
  for (const PoseParam p : all_params())
    out.append(prefix).append(owner).append(".").append(param_name(p)).append(" ").append(number(pose[p])).append("\n");
}

[[noreturn]] void fail(std::size_t line, const std::string& what) {
  throw std::runtime_error("face text line " + std::to_string(line) + ": " + what);
}

// In the classic locale whatever the program's (libc++ 14, emscripten's, has no
// floating-point from_chars).
double parse_number(std::string_view text, std::size_t line) {
  std::istringstream in{std::string(text)};
  in.imbue(std::locale::classic());
  double v = 0;
  in >> v;
  if (text.empty() || in.fail() || !in.eof()) fail(line, "\"" + std::string(text) + "\" is not a number");
  return v;
}

// "a.b.c" → {"a", "b", "c"}; absent parts are empty.
std::array<std::string_view, 3> split_key(std::string_view key) {
  std::array<std::string_view, 3> parts{};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto dot = i < 2 ? key.find('.') : std::string_view::npos;
    parts[i] = key.substr(0, dot);
    if (dot == std::string_view::npos) break;
    key.remove_prefix(dot + 1);
  }
  return parts;
}

}  // namespace

std::string face_text(const FaceModel& face) {
  std::string out = "name " + face.name() + "\n";
  for (const Viseme v : all_visemes()) pose_lines(out, "viseme.", viseme_name(v), face.viseme_pose(v));
  for (const Viseme v : all_visemes()) {
    const std::string owner = "dominance." + std::string(viseme_name(v));
    out += owner + ".lips " + number(face.dominance(v).lips) + "\n";
    out += owner + ".jaw " + number(face.dominance(v).jaw) + "\n";
  }
  for (std::size_t e = 0; e < kExpressionCount; ++e) {
    const auto expression = static_cast<Expression>(e);
    pose_lines(out, "expression.", expression_name(expression), face.expression_offset(expression));
  }
  for (const auto& t : motion_tunable_fields())
    out.append("motion.").append(t.name).append(" ").append(number(face.tunables().*t.field)).append("\n");
  for (const auto& [part, colour] : face.look_colours()) out += "colour." + part + " " + colour + "\n";
  for (const auto& [part, value] : face.look_proportions()) out += "proportion." + part + " " + number(value) + "\n";
  if (const auto& photo = face.photo()) {
    // The picture itself is not text: only its file's name (a reader gets it apart, the
    // browser from avspeechd's GET /face/NAME/image).
    out += "photo.image " + std::filesystem::path(photo->image).filename().string() + "\n";
    out += "photo.head_turn_share " + number(photo->head_turn_share) + "\n";
    pose_lines(out, "photo.", "pose", photo->pose);
    for (const auto& [name, xy] : photo->landmarks) {
      out += "photo.landmark." + name;
      for (const double v : xy) out += " " + number(v);
      out += "\n";
    }
  }
  return out;
}

FaceParts face_parts_from_text(std::string_view text) {
  FaceParts parts;
  std::size_t line_number = 0;
  while (!text.empty()) {
    ++line_number;
    const auto end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
    if (line.empty()) continue;
    const auto space = line.find(' ');
    if (space == std::string_view::npos) fail(line_number, "no value");
    const std::string_view key = line.substr(0, space), value = line.substr(space + 1);
    const auto [kind, owner, field] = split_key(key);
    const bool two_part = kind == "motion" || kind == "colour" || kind == "proportion" ||
                          (kind == "photo" && (owner == "image" || owner == "head_turn_share"));
    if (two_part && !field.empty()) fail(line_number, "unknown key \"" + std::string(key) + "\"");
    if (kind == "name") {
      parts.name = std::string(value);
    } else if (kind == "viseme" || kind == "dominance") {
      const auto viseme = viseme_from_name(owner);
      if (!viseme) fail(line_number, "unknown viseme \"" + std::string(owner) + "\"");
      const auto v = static_cast<std::size_t>(*viseme);
      if (kind == "dominance") {
        if (field == "lips") parts.dominance[v].lips = parse_number(value, line_number);
        else if (field == "jaw") parts.dominance[v].jaw = parse_number(value, line_number);
        else fail(line_number, "dominance is of the lips or the jaw, not \"" + std::string(field) + "\"");
      } else {
        const auto param = param_from_name(field);
        if (!param) fail(line_number, "unknown pose parameter \"" + std::string(field) + "\"");
        parts.visemes[v][*param] = parse_number(value, line_number);
      }
    } else if (kind == "expression") {
      const auto expression = expression_from_name(owner);
      const auto param = param_from_name(field);
      if (!expression || !param) fail(line_number, "unknown expression offset \"" + std::string(key) + "\"");
      parts.expressions[static_cast<std::size_t>(*expression)][*param] = parse_number(value, line_number);
    } else if (kind == "motion") {
      const MotionTunableField* found = nullptr;
      for (const auto& t : motion_tunable_fields())
        if (t.name == owner) found = &t;
      if (!found) fail(line_number, "unknown motion tunable \"" + std::string(owner) + "\"");
      parts.tunables.*(found->field) = parse_number(value, line_number);
    } else if (kind == "colour") {
      parts.look_colours[std::string(owner)] = std::string(value);
    } else if (kind == "proportion") {
      parts.look_proportions[std::string(owner)] = parse_number(value, line_number);
    } else if (kind == "photo") {
      if (!parts.photo) parts.photo.emplace();
      if (owner == "image") {
        parts.photo->image = std::string(value);
      } else if (owner == "head_turn_share") {
        parts.photo->head_turn_share = parse_number(value, line_number);
      } else if (owner == "pose") {
        const auto param = param_from_name(field);
        if (!param) fail(line_number, "unknown pose parameter \"" + std::string(field) + "\"");
        parts.photo->pose[*param] = parse_number(value, line_number);
      } else if (owner == "landmark" && !field.empty()) {
        auto& xy = parts.photo->landmarks[std::string(field)];
        if (!xy.empty()) fail(line_number, "landmark \"" + std::string(field) + "\" is given twice");
        for (std::string_view rest = value; !rest.empty();) {
          const auto gap = rest.find(' ');
          xy.push_back(parse_number(rest.substr(0, gap), line_number));
          rest.remove_prefix(gap == std::string_view::npos ? rest.size() : gap + 1);
        }
      } else {
        fail(line_number, "unknown key \"" + std::string(key) + "\"");
      }
    } else {
      fail(line_number, "unknown key \"" + std::string(key) + "\"");
    }
  }
  return parts;
}

}  // namespace avspeech::animation
