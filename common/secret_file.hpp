#pragma once
// A secret (an access token, a password) kept in a file of its own, readable by its user
// only, rather than on a command line where every user of the machine can read it.
#include <string>
#include <string_view>

namespace avspeech {

// The file's first line, without trailing spaces or CR. Throws std::runtime_error naming
// `what` and the path when the file cannot be read or that line is empty.
std::string read_secret_file(const std::string& path, std::string_view what);

}  // namespace avspeech
