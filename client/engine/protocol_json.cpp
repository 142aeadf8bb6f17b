#include "client/engine/protocol_json.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>
#include <vector>

#include "common/protocol_constants.hpp"
#include "common/ascii.hpp"

namespace avspeech::engine {
namespace {

std::string snake_of(std::string_view camel) {
  std::string out;
  for (const char c : camel) {
    if (std::isupper(static_cast<unsigned char>(c))) {
      out += '_';
      out += ascii_lowercase(c);
    } else {
      out += c;
    }
  }
  return out;
}

// The field by its JSON name or its proto name; nullptr when absent (or null: its default).
const Json* member(const Json& object, std::string_view camel) {
  if (!object.is_object()) throw std::invalid_argument("expected an object, got " + std::string(object.type_name()));
  auto it = object.find(camel);
  if (it == object.end()) it = object.find(snake_of(camel));
  if (it == object.end() || it->is_null()) return nullptr;
  return &*it;
}

[[noreturn]] void bad(std::string_view field, const std::string& why) {
  throw std::invalid_argument("field \"" + std::string(field) + "\": " + why);
}

// An integer of type T from a JSON number or a decimal string (as protobuf writes 64-bit ones).
template <typename T>
T integer(const Json& object, std::string_view field) {
  const Json* v = member(object, field);
  if (!v) return T{0};
  if (v->is_string()) {
    const std::string& text = v->get_ref<const std::string&>();
    T out{};
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    if (ec == std::errc::result_out_of_range) bad(field, "\"" + text + "\" is outside its type");
    if (ec != std::errc() || end != text.data() + text.size()) bad(field, "\"" + text + "\" is not an integer");
    return out;
  }
  if (v->is_number_unsigned()) {
    const auto u = v->get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) bad(field, std::to_string(u) + " is outside its type");
    return static_cast<T>(u);
  }
  if (v->is_number_integer()) {
    const auto i = v->get<std::int64_t>();
    if (std::cmp_less(i, std::numeric_limits<T>::min()) || std::cmp_greater(i, std::numeric_limits<T>::max()))
      bad(field, std::to_string(i) + " is outside its type");
    return static_cast<T>(i);
  }
  if (v->is_number_float()) {
    // Protobuf takes a float that is a whole number within the type.
    const double d = v->get<double>();
    if (!(std::floor(d) == d && d >= static_cast<double>(std::numeric_limits<T>::min()) &&
          d < static_cast<double>(std::numeric_limits<T>::max())))
      bad(field, v->dump() + " is not an integer of its type");
    return static_cast<T>(d);
  }
  bad(field, "expected an integer, got " + std::string(v->type_name()));
}

std::string text(const Json& object, std::string_view field) {
  const Json* v = member(object, field);
  if (!v) return {};
  if (!v->is_string()) bad(field, "expected a string, got " + std::string(v->type_name()));
  return v->get<std::string>();
}

bool flag(const Json& object, std::string_view field) {
  const Json* v = member(object, field);
  if (!v) return false;
  if (!v->is_boolean()) bad(field, "expected true or false, got " + std::string(v->type_name()));
  return v->get<bool>();
}

const Json& list(const Json& object, std::string_view field) {
  static const Json empty = Json::array();
  const Json* v = member(object, field);
  if (!v) return empty;
  if (!v->is_array()) bad(field, "expected a list, got " + std::string(v->type_name()));
  return *v;
}

// A list of numbers (protobuf writes a NaN or an infinity as a string: those are refused).
std::vector<float> floats(const Json& object, std::string_view field) {
  std::vector<float> out;
  for (const Json& v : list(object, field)) {
    if (!v.is_number()) bad(field, "expected numbers, got " + v.dump());
    out.push_back(v.get<float>());
  }
  return out;
}

std::string upper(std::string_view name) {
  std::string out(name);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

// An enum field: the model's value whose wire name it is; `otherwise` when absent or unknown.
template <typename Enum, std::size_t Count>
Enum enum_field(const Json& object, std::string_view field, Enum otherwise) {
  const Json* v = member(object, field);
  if (!v) return otherwise;
  if (!v->is_string()) bad(field, "expected the enum's name, got " + v->dump());
  for (std::size_t i = 0; i < Count; ++i)
    if (wire_name(static_cast<Enum>(i)) == v->get_ref<const std::string&>()) return static_cast<Enum>(i);
  return otherwise;
}

}  // namespace

std::string wire_name(PlaybackState state) { return "PLAYBACK_" + upper(state_name(state)); }
std::string wire_name(AudioAnchor::Reason reason) { return "ANCHOR_" + upper(reason_name(reason)); }
std::string wire_name(animation::Expression expression) {
  return "EMOTION_" + upper(animation::expression_name(expression));
}

EnvelopeField envelope_field(const Json& envelope) {
  if (!envelope.is_object()) throw std::invalid_argument("not an Envelope: " + std::string(envelope.type_name()));
  EnvelopeField out;
  for (const auto& [key, value] : envelope.items()) {
    if (value.is_null()) continue;
    if (out.value) throw std::invalid_argument("an Envelope with two messages (\"" + out.name + "\", \"" + key + "\")");
    out.name = key;
    // the proto name of a oneof field, in its JSON name
    for (std::size_t at; (at = out.name.find('_')) != std::string::npos && at + 1 < out.name.size();)
      out.name.replace(at, 2, 1, static_cast<char>(std::toupper(static_cast<unsigned char>(out.name[at + 1]))));
    out.value = &value;
  }
  if (!out.value) throw std::invalid_argument("an empty Envelope");
  if (!out.value->is_object()) throw std::invalid_argument("\"" + out.name + "\" is not a message");
  return out;
}

TimelineMessage timeline_from_json(const Json& m) {
  TimelineMessage out;
  out.utterance = integer<std::uint64_t>(m, "utterance");
  out.sample_rate = integer<std::int32_t>(m, "sampleRate");
  TimelineChunk& c = out.chunk;
  c.begin = integer<std::int64_t>(m, "begin");
  c.end = integer<std::int64_t>(m, "end");
  c.final = flag(m, "final");
  for (const Json& p : list(m, "phonemes"))
    c.phonemes.push_back({text(p, "ipa"), integer<std::int64_t>(p, "start"), integer<std::int64_t>(p, "duration"),
                          integer<std::int64_t>(p, "closure")});
  for (const Json& v : list(m, "visemes")) {
    const std::string name = text(v, "viseme");
    const auto viseme = name.empty() ? std::optional<Viseme>(Viseme::sil) : viseme_from_name(name);
    if (!viseme) throw std::invalid_argument("timeline chunk has an unknown viseme \"" + name + "\"");
    c.visemes.push_back({*viseme, integer<std::int64_t>(v, "start"), integer<std::int64_t>(v, "duration"),
                         integer<std::uint32_t>(v, "phoneme")});
  }
  for (const Json& w : list(m, "words"))
    c.words.push_back({text(w, "text"), integer<std::uint32_t>(w, "textBegin"), integer<std::uint32_t>(w, "textLength"),
                       integer<std::int64_t>(w, "start"), integer<std::int64_t>(w, "duration")});
  for (const Json& s : list(m, "sentences"))
    c.sentences.push_back({integer<std::uint32_t>(s, "textBegin"), integer<std::int64_t>(s, "start"), flag(s, "question")});
  for (const Json& k : list(m, "marks")) c.marks.push_back({text(k, "name"), integer<std::int64_t>(k, "position")});
  for (const Json& run : list(m, "prosody"))
    append_prosody_run(c.prosody, integer<std::int64_t>(run, "first"), integer<std::int32_t>(run, "hop"), floats(run, "f0Hz"),
                       floats(run, "loudnessDb"));
  return out;
}

AudioAnchor anchor_from_json(const Json& m) {
  AudioAnchor a;
  a.server_time = from_ns(integer<std::int64_t>(m, "serverTimeNs"));
  a.utterance = integer<std::uint64_t>(m, "utterance");
  a.position = integer<std::int64_t>(m, "position");
  a.rate_millihertz = integer<std::int64_t>(m, "rateMillihertz");
  a.state = enum_field<PlaybackState, 4>(m, "state", PlaybackState::stopped);
  a.reason = enum_field<AudioAnchor::Reason, 8>(m, "reason", AudioAnchor::Reason::periodic);
  return a;
}

EmotionSetting expression_from_json(const Json& m) {
  return {enum_field<animation::Expression, animation::kExpressionCount>(m, "emotion", animation::Expression::neutral),
          std::min(integer<std::uint32_t>(m, "intensityPercent"), 100u) / 100.0};
}

LookTarget look_from_json(const Json& m) {
  // A display clamps what it cannot show (the server refuses more than this).
  const auto angle = [&](std::string_view field, double limit) {
    const Json* v = member(m, field);
    if (!v) return 0.0;
    if (!v->is_number()) bad(field, "expected a number, got " + std::string(v->type_name()));
    const double d = v->get<double>();
    return std::isfinite(d) ? std::clamp(d, -limit, limit) : 0.0;
  };
  return {angle("yawDeg", 60), angle("pitchDeg", 40)};
}

std::int64_t clock_reply_t1(const Json& reply) { return integer<std::int64_t>(reply, "clientSendNs"); }

ClockSample clock_sample_from_json(const Json& reply, std::int64_t t4) {
  return {clock_reply_t1(reply), integer<std::int64_t>(reply, "serverReceiveNs"),
          integer<std::int64_t>(reply, "serverSendNs"), t4};
}

std::uint64_t uint64_field(const Json& object, std::string_view field) { return integer<std::uint64_t>(object, field); }
std::string string_field(const Json& object, std::string_view field) { return text(object, field); }

std::string error_message(const Json& error) {
  const std::string message = text(error, "message");
  return message.empty() ? text(error, "code") : message;
}

std::string hello_json(std::string_view role, std::string_view name, std::string_view token) {
  Json hello{{"protocolVersion", protocol::kVersion}, {"role", role}, {"clientName", name}};
  if (!token.empty()) hello["token"] = token;
  return Json{{"hello", std::move(hello)}}.dump();
}

std::string clock_request_json(std::int64_t t1) {
  return Json{{"clockRequest", {{"clientSendNs", std::to_string(t1)}}}}.dump();
}

std::string request_json(Json request, std::uint64_t id) {
  if (!request.is_object()) throw std::invalid_argument("a request is a JSON object, e.g. {\"speak\": {\"text\": \"Hi\"}}");
  request["id"] = std::to_string(id);
  return Json{{"request", std::move(request)}}.dump();
}

}  // namespace avspeech::engine
