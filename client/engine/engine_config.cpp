#include "client/engine/engine_config.hpp"

#include <nlohmann/json.hpp>

#include "common/json_fields.hpp"

namespace avspeech::engine {
namespace {

using Json = nlohmann::json;

void read_clock(const Json& clock, const JsonFields& fields, EngineConfig& c) {
  if (!clock.is_object()) fields.bad("clock", "expected an object");
  for (const auto& [key, v] : clock.items()) {
    const std::string k = "clock." + key;
    if (key == "keep") c.exchange.keep = fields.boolean(v, k);
    else if (key == "warm_up") c.exchange.warm_up = fields.boolean(v, k);
    else if (!set_clock_option(c.clock, key, v, fields, k)) fields.bad(k, "unknown key");
  }
}

}  // namespace

EngineConfig parse_engine_config(std::string_view text) {
  EngineConfig c;
  if (text.empty()) return c;
  const Json config = Json::parse(text.begin(), text.end(), nullptr, false);
  if (config.is_discarded()) throw std::invalid_argument("engine config: not JSON");
  if (!config.is_object()) throw std::invalid_argument("engine config: expected a JSON object");
  const JsonFields fields("engine config");
  for (const auto& [key, v] : config.items()) {
    if (key == "face") {
      if (!v.is_null()) c.face_text = fields.text(v, key);
    } else if (key == "motion") c.motion = fields.text(v, key);
    else if (key == "still") c.still = fields.boolean(v, key);
    else if (key == "role") c.role = fields.text(v, key);
    else if (key == "name") c.name = fields.text(v, key);
    else if (key == "token") c.token = fields.text(v, key);
    else if (key == "kept_utterances") c.kept_utterances = fields.count<std::size_t>(v, key, 1, 1 << 16);
    else if (key == "clock") read_clock(v, fields, c);
    else fields.bad(key, "unknown key");
  }
  return c;
}

}  // namespace avspeech::engine
