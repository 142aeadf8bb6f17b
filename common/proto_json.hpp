#pragma once
// Protobuf messages as canonical JSON (lowerCamelCase names): data files, and one-message
// texts such as MQTT payloads.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <google/protobuf/message.h>

namespace avspeech {

// Throws std::runtime_error naming the file and protobuf's reason when the file is
// missing or does not parse as the message.
void load_json_message(const std::filesystem::path& path, google::protobuf::Message& message);

// Parses `json` into `message`; unknown names are refused (JSON is typed by people, and a
// misspelt field should say so). Returns protobuf's reason when it does not parse.
std::optional<std::string> parse_json_message(std::string_view json, google::protobuf::Message& message);

// One line of compact JSON. With `with_defaults`, fields at their default value are
// written too (`"online":false` rather than nothing), for readers that look for them.
std::string to_json_text(const google::protobuf::Message& message, bool with_defaults = false);

}  // namespace avspeech
