#pragma once
// `avspeech say --stream`: standard input spoken as it arrives, as one streamed utterance.
#include <chrono>
#include <cstdint>
#include <vector>

#include "client/net/server_connection.hpp"

namespace avspeech::cli {

// Sends standard input to the open stream `stream` as it arrives (each read(2) as one
// AppendStream, the bytes as they came), closes the stream at its end, and prints the
// utterance's events until it has been heard. `early` are messages that came with the
// OpenStream answer; `timeout` bounds each request's answer. Returns the exit status:
// 0 FINISHED, 1 refused, cancelled or failed.
int stream_standard_input(ServerConnection& connection, std::uint64_t stream, const std::vector<v1::Envelope>& early,
                          std::chrono::milliseconds timeout);

}  // namespace avspeech::cli
