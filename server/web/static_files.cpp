#include "server/web/static_files.hpp"

#include <algorithm>
#include <array>
#include <utility>

namespace avspeech::web {

StaticFiles::StaticFiles(std::filesystem::path root) : root_(std::move(root)) {}

std::string content_type_of(const std::filesystem::path& path) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 9> types{{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".wasm", "application/wasm"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".png", "image/png"},
      {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"},
  }};
  const std::string extension = path.extension().string();
  for (const auto& [ext, type] : types)
    if (extension == ext) return std::string(type);
  return "application/octet-stream";
}

std::optional<StaticFile> StaticFiles::find(std::string_view target) const {
  target = target.substr(0, target.find('?'));
  if (target == "/" || target.empty()) target = "/index.html";
  else if (target == "/control" || target == "/control/") target = "/control.html";
  if (!target.starts_with('/')) return std::nullopt;
  const std::string_view name = target.substr(1);
  // One level of plain names: letters, digits and . - _ only, not starting with a dot.
  const bool plain = !name.empty() && name.front() != '.' &&
                     std::all_of(name.begin(), name.end(), [](char c) {
                       return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                              c == '-' || c == '_';
                     });
  if (!plain || name.find("..") != std::string_view::npos) return std::nullopt;
  std::filesystem::path path = root_ / std::string(name);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  return StaticFile{path, content_type_of(path)};
}

}  // namespace avspeech::web
