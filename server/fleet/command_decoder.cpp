#include "server/fleet/command_decoder.hpp"

#include <google/protobuf/util/time_util.h>

#include "common/log.hpp"
#include "common/proto_json.hpp"
#include "common/saturating_time.hpp"

namespace avspeech::fleet {

namespace {

using google::protobuf::util::TimeUtil;

// Nanoseconds since the epoch; a time beyond 2262 or before 1678 saturates, and so stays
// after, or before, every clock reading.
Nanoseconds since_epoch(const google::protobuf::Timestamp& t) { return saturating_nanoseconds(t.seconds(), t.nanos()); }

Nanoseconds since_epoch(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<Nanoseconds>(t.time_since_epoch());
}

std::string wall_text(std::chrono::system_clock::time_point t) {
  return TimeUtil::ToString(TimeUtil::NanosecondsToTimestamp(since_epoch(t).count()));
}

}  // namespace

std::variant<v1::FleetCommand, Refusal> parse_command(std::string_view payload, const CommandLimits& limits) {
  if (payload.size() > limits.max_command_bytes)
    return Refusal{"", v1::ERROR_TOO_LARGE,
                   "command of " + std::to_string(payload.size()) + " bytes; the limit is " +
                       std::to_string(limits.max_command_bytes)};
  v1::FleetCommand command;
  if (auto error = parse_json_message(payload, command))
    return Refusal{"", v1::ERROR_BAD_MESSAGE, "not a FleetCommand in JSON: " + *error};
  if (command.id().size() > limits.max_id_bytes)
    return Refusal{"", v1::ERROR_INVALID_ARGUMENT,
                   "command id of " + std::to_string(command.id().size()) + " bytes (\"" + printable(command.id(), 40) +
                       "\"); the limit is " + std::to_string(limits.max_id_bytes) + "; not run"};
  return command;
}

std::optional<Refusal> prepare_command(v1::FleetCommand& command, ClockReading now) {
  const auto refuse = [&](v1::ErrorCode code, std::string message) {
    return Refusal{command.id(), code, std::move(message)};
  };
  const auto action = command.request().action_case();
  if (action == v1::Request::ACTION_NOT_SET || action == v1::Request::kSubscribe)
    return refuse(v1::ERROR_BAD_MESSAGE,
                  "a command needs a request: speak, stop, pause, resume, setExpression, calibrate, getStatus, "
                  "listVoices, openStream, appendStream or closeStream");
  const Nanoseconds wall = since_epoch(now.wall);
  if (command.has_not_after()) {
    const Nanoseconds not_after = since_epoch(command.not_after());
    if (wall > not_after) {
      // Centuries late saturates: then the two times say it better than a number of ms.
      const Nanoseconds late = saturating_sub(wall, not_after);
      const std::string by = late == Nanoseconds::max()
                                 ? ""
                                 : std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(late).count()) +
                                       " ms ";
      return refuse(v1::ERROR_INVALID_ARGUMENT, "arrived at " + wall_text(now.wall) + ", " + by +
                                                    "after its notAfter time " +
                                                    TimeUtil::ToString(command.not_after()) + "; not run");
    }
  }
  if (!command.has_start_at()) return std::nullopt;
  v1::Request& r = *command.mutable_request();
  // The kiosk's wall clock (NTP) names the instant; the sink schedules by the server's
  // steady clock, read at the same moment. A startAt centuries away saturates, and the
  // service refuses it as passed or as more than an hour ahead.
  const std::int64_t at = to_ns(saturating_add(now.server, saturating_sub(since_epoch(command.start_at()), wall)));
  if (r.has_speak()) r.mutable_speak()->set_start_at_server_ns(at);
  else if (r.has_calibrate()) r.mutable_calibrate()->set_start_at_server_ns(at);
  else if (r.has_open_stream()) r.mutable_open_stream()->set_start_at_server_ns(at);
  else return refuse(v1::ERROR_INVALID_ARGUMENT, "startAt is for speak, openStream and calibrate only");
  return std::nullopt;
}

}  // namespace avspeech::fleet
