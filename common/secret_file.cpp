#include "common/secret_file.hpp"

#include <fstream>
#include <stdexcept>

namespace avspeech {

std::string read_secret_file(const std::string& path, std::string_view what) {
  std::ifstream in(path);
  std::string secret;
  if (!in || !std::getline(in, secret)) throw std::runtime_error(std::string(what) + ": cannot read " + path);
  while (!secret.empty() && (secret.back() == '\r' || secret.back() == ' ')) secret.pop_back();
  if (secret.empty()) throw std::runtime_error(std::string(what) + ": " + path + " holds nothing on its first line");
  return secret;
}

}  // namespace avspeech
