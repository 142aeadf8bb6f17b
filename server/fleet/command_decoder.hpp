#pragma once
// What a kiosk makes of one message on its command topics before the speech service sees
// it: the checks that need nothing but the payload and the clocks. Everything in the
// payload comes from whoever may publish on the broker, so every size is bounded and every
// time may be any instant a Timestamp can name (0001-01-01 to 9999-12-31): the arithmetic
// on them saturates (common/saturating_time.hpp).
#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "avspeech/v1/fleet.pb.h"
#include "common/time.hpp"

namespace avspeech::fleet {

// Both clocks read at one instant: a command's wall-clock times become server times.
struct ClockReading {
  ServerTime server;
  std::chrono::system_clock::time_point wall;
};

struct CommandLimits {
  std::size_t max_command_bytes = 2 << 20;
  std::size_t max_id_bytes = 256;
};

// A command not run, and why: published as an error event.
struct Refusal {
  std::string command_id;  // empty when the command is refused before its id can be trusted
  v1::ErrorCode code = v1::ERROR_BAD_MESSAGE;
  std::string message;
};

// The payload as a FleetCommand (protobuf's JSON mapping), or why not: over the size limit,
// not JSON of a FleetCommand, or an id longer than the limit.
std::variant<v1::FleetCommand, Refusal> parse_command(std::string_view payload, const CommandLimits& limits);

// Whether the command may run `now`: it needs a request a fleet may send, it must not have
// arrived after its notAfter, and its startAt becomes the request's start_at_server_ns (by
// the server clock read at the same instant as the wall clock). The speech service then
// refuses a start that has passed or lies more than an hour ahead, as for any client.
std::optional<Refusal> prepare_command(v1::FleetCommand& command, ClockReading now);

}  // namespace avspeech::fleet
