#include "client/display/rgba_image.hpp"

#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#define STBI_NO_STDIO  // the file is read here, so that the decoder sees only bytes, as in WebAssembly
#include <stb_image.h>

namespace avspeech::display {

namespace {
constexpr int kMaxSide = 4096;
}

RgbaImage decode_image(std::span<const std::uint8_t> file_bytes) {
  if (file_bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error("image: too large a file");
  int width = 0, height = 0, channels = 0;
  const auto* bytes = reinterpret_cast<const stbi_uc*>(file_bytes.data());
  const int length = static_cast<int>(file_bytes.size());
  if (!stbi_info_from_memory(bytes, length, &width, &height, &channels))
    throw std::runtime_error(std::string("image: ") + stbi_failure_reason());
  if (width > kMaxSide || height > kMaxSide)
    throw std::runtime_error("image: " + std::to_string(width) + " x " + std::to_string(height) +
                             " pixels, over the " + std::to_string(kMaxSide) + " x " + std::to_string(kMaxSide) +
                             " this display takes");
  const std::unique_ptr<stbi_uc, void (*)(void*)> decoded(stbi_load_from_memory(bytes, length, &width, &height,
                                                                                 &channels, 4),
                                                          stbi_image_free);
  if (!decoded) throw std::runtime_error(std::string("image: ") + stbi_failure_reason());
  RgbaImage image;
  image.width = width;
  image.height = height;
  image.pixels.assign(decoded.get(), decoded.get() + static_cast<std::size_t>(width) * height * 4);
  return image;
}

RgbaImage load_image(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("image " + file.string() + ": cannot be read");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return decode_image(bytes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
}

}  // namespace avspeech::display
