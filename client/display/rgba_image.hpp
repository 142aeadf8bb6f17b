#pragma once
// A picture in memory as RGBA bytes, decoded from a PNG or JPEG file's bytes by stb_image
// (Debian's libstb-dev), the same decoder natively and in WebAssembly, so both displays
// draw a photo face from the same pixels.
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace avspeech::display {

struct RgbaImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // R, G, B, A; rows of width * 4 bytes, top row first
  const std::uint8_t* at(int x, int y) const { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * 4; }
};

// Throws std::runtime_error saying why: not a PNG or JPEG, truncated, or too large (over
// 4096 x 4096 pixels).
RgbaImage decode_image(std::span<const std::uint8_t> file_bytes);
RgbaImage load_image(const std::filesystem::path& file);

}  // namespace avspeech::display
