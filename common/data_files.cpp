#include "common/data_files.hpp"

#include <cstdlib>
#include <stdexcept>
#include <vector>

#include <unistd.h>

namespace avspeech {
namespace {

std::filesystem::path executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path{} : exe.parent_path();
}

}  // namespace

std::filesystem::path find_data_file(const std::string& relative, const std::filesystem::path& explicit_dir) {
  std::vector<std::filesystem::path> candidates;
  if (!explicit_dir.empty()) candidates.push_back(explicit_dir);
  if (const char* env = std::getenv("AVSPEECH_DATA"); env && *env) candidates.emplace_back(env);
  if (const auto dir = executable_dir(); !dir.empty()) candidates.push_back(dir / ".." / "share" / "avspeech");
  candidates.emplace_back(AVSPEECH_INSTALLED_DATA_DIR);
  candidates.emplace_back(AVSPEECH_SOURCE_DATA_DIR);
  std::string looked;
  for (const auto& dir : candidates) {
    const auto path = dir / relative;
    if (std::filesystem::exists(path)) return path;
    looked += " " + path.string();
  }
  throw std::runtime_error("data file " + relative + " not found; looked in:" + looked);
}

}  // namespace avspeech
