#include "common/proto_json.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <google/protobuf/util/json_util.h>

namespace avspeech {

void load_json_message(const std::filesystem::path& path, google::protobuf::Message& message) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open data file " + path.string());
  std::ostringstream text;
  text << in.rdbuf();
  const auto status = google::protobuf::util::JsonStringToMessage(text.str(), &message);
  if (!status.ok())
    throw std::runtime_error("data file " + path.string() + " is not a valid " + message.GetTypeName() + ": " +
                             std::string(status.message()));
}

}  // namespace avspeech
