#pragma once
// The protocol's messages in their JSON form (docs/protocol.md 2.2: protobuf's canonical JSON
// mapping of the Envelope) read into the display model's values, and the few a display
// writes: the one mapping from the wire to the model, for every display (parsed with
// nlohmann-json, which compiles to WebAssembly as it does natively).
//
// Read as protobuf's JSON parser reads it: fields by their lowerCamel JSON name or their
// proto name, 64-bit integers as strings or numbers, a missing field is its default, enums
// by name (an unknown state, reason or emotion is the default one, as a newer peer's value
// is read by protobuf; an unknown viseme makes the chunk invalid). A number outside its
// field's type throws std::invalid_argument, never wraps.
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "client/core/display_model.hpp"
#include "common/animation/face_model.hpp"
#include "common/audio_anchor.hpp"
#include "common/clock_estimator.hpp"
#include "common/timeline.hpp"

namespace avspeech::engine {

using Json = nlohmann::json;

// The message inside an Envelope: its oneof's JSON name ("timeline", "clockReply", ...) and
// its value. Throws std::invalid_argument for anything but an object holding one message.
struct EnvelopeField {
  std::string name;  // the lowerCamel name, whichever was given
  const Json* value = nullptr;
};
EnvelopeField envelope_field(const Json& envelope);

struct TimelineMessage {
  UtteranceId utterance = 0;
  int sample_rate = 0;
  TimelineChunk chunk;
};
TimelineMessage timeline_from_json(const Json& chunk);
AudioAnchor anchor_from_json(const Json& anchor);
EmotionSetting expression_from_json(const Json& expression);
LookTarget look_from_json(const Json& look);
// A ClockReply with its receive stamp `t4`.
ClockSample clock_sample_from_json(const Json& reply, std::int64_t t4);
// The t1 a ClockReply echoes.
std::int64_t clock_reply_t1(const Json& reply);

// A uint64 field (an id) and a string field of a message, read as every field is (0 or ""
// when absent; std::invalid_argument when of another type or out of range).
std::uint64_t uint64_field(const Json& object, std::string_view field);
std::string string_field(const Json& object, std::string_view field);

// An Error's message text (for refusals).
std::string error_message(const Json& error);

// Written: the Hello, a ClockRequest and a Request (with its id), each as one Envelope.
std::string hello_json(std::string_view role, std::string_view name, std::string_view token);
std::string clock_request_json(std::int64_t t1);
std::string request_json(Json request, std::uint64_t id);

// The protocol's enum names for the model's values ("PLAYBACK_PLAYING", ...).
std::string wire_name(PlaybackState state);
std::string wire_name(AudioAnchor::Reason reason);
std::string wire_name(animation::Expression expression);

}  // namespace avspeech::engine
