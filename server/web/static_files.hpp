#pragma once
// What the web listener serves: the browser display's files (data/web/, and the WebAssembly
// face built beside them), which file a request target names and its content type, and
// texts made at start (the faces, as GET /face/NAME). Only plain names inside the
// directories are served: no "..", no percent escapes, no hidden files, no subdirectories,
// and no symlink whose target lies outside, so a request can never reach outside them.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace avspeech::web {

struct StaticFile {
  std::filesystem::path path;  // a file, or
  const std::string* text = nullptr;  // a text held in memory
  std::string content_type;
};

class StaticFiles {
 public:
  // The directories are searched in order (the first holding a name serves it).
  explicit StaticFiles(std::vector<std::filesystem::path> roots);

  // Served at `target` (an absolute path of plain names, e.g. "/face/default").
  void add_text(std::string target, std::string text, std::string content_type);

  // "/" is the display page, "/control" the control page; a query string is ignored.
  // nullopt for anything that is neither a text added nor a regular file in a directory.
  std::optional<StaticFile> find(std::string_view target) const;
  const std::vector<std::filesystem::path>& roots() const { return roots_; }

 private:
  std::vector<std::filesystem::path> roots_;
  std::vector<std::filesystem::path> real_roots_;  // canonical: what a served file must lie within
  std::map<std::string, std::pair<std::string, std::string>, std::less<>> texts_;  // target → text, type
};

// A name a request may use: letters, digits and . - _ only, not starting with a dot.
bool plain_name(std::string_view name);

std::string content_type_of(const std::filesystem::path& path);

}  // namespace avspeech::web
