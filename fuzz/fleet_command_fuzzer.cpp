// The fleet's command decoder (server/fleet/command_decoder): what a kiosk makes of one MQTT
// payload, under any clock. The first 16 bytes of the input are the two clock readings
// (server steady clock, wall clock: any int64 each), the rest is the payload. Whatever
// arrives, a refusal says why, a command that passes has an id within the limit, and no
// time arithmetic overflows (UBSan halts the run if one does).
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "server/fleet/command_decoder.hpp"

using namespace avspeech;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::int64_t server_ns = 0, wall_ns = 0;
  if (size >= 16) {
    std::memcpy(&server_ns, data, 8);
    std::memcpy(&wall_ns, data + 8, 8);
    data += 16;
    size -= 16;
  }
  const fleet::CommandLimits limits{4096, 64};
  auto parsed = fleet::parse_command(std::string_view(reinterpret_cast<const char*>(data), size), limits);
  if (const auto* refused = std::get_if<fleet::Refusal>(&parsed)) {
    if (refused->message.empty()) std::abort();
    return 0;
  }
  v1::FleetCommand& command = std::get<v1::FleetCommand>(parsed);
  if (command.id().size() > limits.max_id_bytes) std::abort();
  const fleet::ClockReading now{from_ns(server_ns),
                                std::chrono::system_clock::time_point(std::chrono::nanoseconds(wall_ns))};
  const bool had_start = command.has_start_at();
  if (const auto refused = fleet::prepare_command(command, now)) {
    if (refused->message.empty() || refused->command_id != command.id()) std::abort();
    return 0;
  }
  const v1::Request& r = command.request();
  if (had_start && !r.speak().has_start_at_server_ns() && !r.calibrate().has_start_at_server_ns() &&
      !r.open_stream().has_start_at_server_ns())
    std::abort();  // a startAt that passed must have become the request's start time
  return 0;
}
