#pragma once
// The browser display's files (data/web/): which file a request target names, and its
// content type. Only plain names inside the directory are served: no "..", no percent
// escapes, no hidden files, so a request can never reach outside it.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace avspeech::web {

struct StaticFile {
  std::filesystem::path path;
  std::string content_type;
};

class StaticFiles {
 public:
  explicit StaticFiles(std::filesystem::path root);

  // "/" is the display page, "/control" the control page; a query string is ignored.
  // nullopt for anything that is not a regular file under the root.
  std::optional<StaticFile> find(std::string_view target) const;
  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
};

std::string content_type_of(const std::filesystem::path& path);

}  // namespace avspeech::web
