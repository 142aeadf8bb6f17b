#include "server/web/static_files.hpp"

#include <algorithm>
#include <array>
#include <utility>

namespace avspeech::web {

namespace {

// Whether `path` is `root` or lies below it, both canonical (no symlinks, no "..").
bool within(const std::filesystem::path& path, const std::filesystem::path& root) {
  const auto [r, p] = std::mismatch(root.begin(), root.end(), path.begin(), path.end());
  return r == root.end();
}

}  // namespace

StaticFiles::StaticFiles(std::vector<std::filesystem::path> roots) : roots_(std::move(roots)) {
  for (const auto& root : roots_) {
    std::error_code ec;
    const auto real = std::filesystem::canonical(root, ec);  // a root may itself be a symlink
    real_roots_.push_back(ec ? root : real);
  }
}

void StaticFiles::add_text(std::string target, std::string text, std::string content_type) {
  texts_[std::move(target)] = {std::move(text), std::move(content_type)};
}

bool plain_name(std::string_view name) {
  return !name.empty() && name.front() != '.' && name.find("..") == std::string_view::npos &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '-' ||
                  c == '_';
         });
}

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
  else if (target == "/face-maker" || target == "/face-maker/") target = "/face-maker.html";
  if (!target.starts_with('/')) return std::nullopt;
  if (const auto text = texts_.find(target); text != texts_.end())
    return StaticFile{{}, &text->second.first, text->second.second};
  const std::string_view name = target.substr(1);
  if (!plain_name(name)) return std::nullopt;
  for (std::size_t i = 0; i < roots_.size(); ++i) {
    const std::filesystem::path path = roots_[i] / std::string(name);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) continue;
    // A symlink is followed only where it stays inside the directory.
    const auto real = std::filesystem::canonical(path, ec);
    if (ec || !within(real, real_roots_[i])) continue;
    return StaticFile{real, nullptr, content_type_of(path)};
  }
  return std::nullopt;
}

}  // namespace avspeech::web
