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

std::optional<std::string> parse_json_message(std::string_view json, google::protobuf::Message& message) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(std::string(json), &message, options);
  if (status.ok()) return std::nullopt;
  return std::string(status.message());
}

std::string to_json_text(const google::protobuf::Message& message, bool with_defaults) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  options.always_print_primitive_fields = with_defaults;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

}  // namespace avspeech
