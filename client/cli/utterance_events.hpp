#pragma once
// Following one utterance on a control connection: its events printed as JSON lines as
// they arrive, until it has been heard to the end, cancelled or failed.
#include <cstdint>
#include <optional>
#include <vector>

#include "client/net/server_connection.hpp"

namespace avspeech::cli {

// Prints `message` if it is an event of `utterance`; once it is the utterance's end, returns
// the exit status: 0 FINISHED, 1 CANCELLED or FAILED (saying so on stderr).
std::optional<int> follow_event(const v1::Envelope& message, std::uint64_t utterance);

// Prints the utterance's events until it has ended; `early` are messages that arrived with the
// answer that named it. Returns the exit status, as follow_event.
int wait_until_heard(ServerConnection& connection, std::uint64_t utterance, const std::vector<v1::Envelope>& early);

// Says on stderr why the server refused a request (its Error answer); returns 1.
int refused(const v1::Envelope& answer);

}  // namespace avspeech::cli
