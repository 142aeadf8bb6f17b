#pragma once
// Where avspeech finds its data files (viseme mapping, faces): an explicit directory, then
// $AVSPEECH_DATA, then the installed share/avspeech next to the binary, then the source tree.
#include <filesystem>
#include <string>

namespace avspeech {

// Throws std::runtime_error listing the places it looked when the file is in none of them.
std::filesystem::path find_data_file(const std::string& relative, const std::filesystem::path& explicit_dir = {});

}  // namespace avspeech
