#pragma once
// Reads a data file written as a protobuf message in canonical JSON.
#include <filesystem>

#include <google/protobuf/message.h>

namespace avspeech {

// Throws std::runtime_error naming the file and protobuf's reason when the file is
// missing or does not parse as the message.
void load_json_message(const std::filesystem::path& path, google::protobuf::Message& message);

}  // namespace avspeech
