#include "client/web/wire_names.hpp"

#include <cctype>
#include <stdexcept>
#include <string>

namespace avspeech::web {
namespace {

// "PREFIX_NAME" → "name"; throws when the prefix is not there.
std::string model_name(std::string_view wire, std::string_view prefix) {
  if (wire.substr(0, prefix.size()) != prefix)
    throw std::invalid_argument("\"" + std::string(wire) + "\" is not a " + std::string(prefix) + "* name");
  std::string name(wire.substr(prefix.size()));
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

template <typename Enum, std::size_t Count, typename NameOf>
Enum find(std::string_view wire, std::string_view prefix, NameOf name_of) {
  const std::string name = model_name(wire, prefix);
  for (std::size_t i = 0; i < Count; ++i)
    if (name == name_of(static_cast<Enum>(i))) return static_cast<Enum>(i);
  throw std::invalid_argument("unknown " + std::string(prefix) + "* name \"" + std::string(wire) + "\"");
}

}  // namespace

PlaybackState playback_state_from_wire(std::string_view name) {
  return find<PlaybackState, 4>(name, "PLAYBACK_", [](PlaybackState s) { return std::string_view(state_name(s)); });
}

AudioAnchor::Reason anchor_reason_from_wire(std::string_view name) {
  return find<AudioAnchor::Reason, 8>(name, "ANCHOR_",
                                      [](AudioAnchor::Reason r) { return std::string_view(reason_name(r)); });
}

animation::Expression expression_from_wire(std::string_view name) {
  return find<animation::Expression, animation::kExpressionCount>(
      name, "EMOTION_", [](animation::Expression e) { return animation::expression_name(e); });
}

}  // namespace avspeech::web
