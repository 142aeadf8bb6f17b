#include "bench/acoustic/photo_lips.hpp"

#include <stdexcept>

#include "client/display/face_painter.hpp"
#include "common/animation/face_model.hpp"

namespace avspeech::acoustic {

std::vector<PoseFrame> photo_pixel_frames(const std::string& poses_path, const std::string& face_file) {
  const auto face = animation::FaceModel::load(face_file);
  display::FaceLook look = display::look_of(face);
  if (!look.photo) throw std::runtime_error(face_file + ": not a photo face");
  // The mouth's whole inside in one colour nothing else has (teeth and tongue too): any of it
  // showing is lips apart.
  look.cavity = look.teeth = look.tongue = {0, 255, 0, 255};
  display::FacePainter painter(look);
  constexpr int kWidth = 320, kHeight = 240;
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(kWidth) * kHeight * 4);
  const display::Canvas canvas{pixels.data(), kWidth * 4, kWidth, kHeight};

  const PoseTable table = read_pose_table(poses_path);
  std::vector<PoseFrame> frames;
  for (const auto& fields : table.rows) {
    animation::Pose pose;
    for (std::size_t i = 0; i < table.names.size(); ++i)
      if (const auto p = animation::param_from_name(table.names[i])) pose[*p] = std::stod(fields[i]);
    painter.paint_over_last(canvas, pose);
    long cavity = 0;
    for (std::size_t i = 0; i < pixels.size(); i += 4) cavity += pixels[i] == 0 && pixels[i + 1] == 255 && pixels[i + 2] == 0;
    frames.push_back({std::stod(fields[0]), cavity == 0 ? 1.0 : 0.0});
  }
  return frames;
}

}  // namespace avspeech::acoustic
