#include "client/engine/view_json.hpp"

#include "client/engine/protocol_json.hpp"

namespace avspeech::engine {

using Json = nlohmann::json;

namespace {

const char* connection_name(ConnectionState c) {
  switch (c) {
    case ConnectionState::connecting: return "connecting";
    case ConnectionState::connected: return "connected";
    case ConnectionState::disconnected: return "disconnected";
  }
  return "disconnected";
}

}  // namespace

Json pose_names_json() {
  Json names = Json::array();
  for (const auto p : animation::all_params()) names.push_back(std::string(animation::param_name(p)));
  return names;
}

Json view_json(const SpeechView& view, const Frame& frame, const display::OverlayText& overlay, int sample_rate) {
  Json pose = Json::object();
  for (const auto p : animation::all_params()) pose[std::string(animation::param_name(p))] = frame.pose[p];
  Json caption = Json::array();
  for (const auto& run : overlay.caption) caption.push_back({{"text", run.text}, {"highlighted", run.highlighted}});
  return {
      {"connection", connection_name(view.connection)},
      {"clock",
       {{"ready", view.clock_ready},
        {"server_ns", view.server_ns},
        {"offset_ns", view.offset_ns},
        {"settled", view.clock_settled},
        {"offset_moved_ns", view.offset_moved_ns},
        {"round_trip_ns", view.round_trip_ns},
        {"error_bound_ns", view.error_bound_ns}}},
      {"utterance", view.reading.utterance},
      {"position", view.reading.position},
      {"state", wire_name(view.reading.state)},
      {"sample_rate", view.timeline ? view.timeline->sample_rate() : sample_rate},
      {"phoneme", frame.phoneme ? Json(frame.phoneme->ipa) : Json(nullptr)},
      {"viseme", std::string(viseme_name(frame.viseme))},
      {"word", frame.word ? Json(frame.word->text) : Json(nullptr)},
      {"expression", {{"emotion", wire_name(view.expression.expression)}, {"intensity", view.expression.intensity}}},
      {"pose", std::move(pose)},
      {"overlay",
       {{"caption", std::move(caption)},
        {"phoneme", overlay.phoneme},
        {"viseme", overlay.viseme},
        {"status", overlay.status}}},
  };
}

Json timeline_json(const UtteranceTimeline& t) {
  Json phonemes = Json::array(), visemes = Json::array(), words = Json::array();
  for (const auto& p : t.phonemes())
    phonemes.push_back({{"ipa", p.ipa}, {"start", p.start}, {"duration", p.duration}, {"closure", p.closure}});
  for (const auto& v : t.visemes())
    visemes.push_back({{"viseme", std::string(viseme_name(v.viseme))},
                       {"start", v.start},
                       {"duration", v.duration},
                       {"phoneme", v.phoneme}});
  for (const auto& w : t.words())
    words.push_back({{"text", w.text},
                     {"textBegin", w.text_begin},
                     {"textLength", w.text_length},
                     {"start", w.start},
                     {"duration", w.duration}});
  return {{"utterance", t.id()},       {"sample_rate", t.sample_rate()}, {"covered_end", t.covered_end()},
          {"finished", t.finished()},  {"phonemes", std::move(phonemes)}, {"visemes", std::move(visemes)},
          {"words", std::move(words)}};
}

}  // namespace avspeech::engine
