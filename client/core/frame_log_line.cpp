#include "client/core/frame_log_line.hpp"

#include <cstdio>

#include "common/json_line.hpp"

namespace avspeech {

std::string frame_log_line(LocalTime seen, const SpeechView& view, const Frame& frame, int sample_rate, bool flash) {
  std::string pose = "{";
  for (const auto p : animation::all_params()) {
    char value[32];
    std::snprintf(value, sizeof value, "%s\"%.*s\":%.4f", pose.size() > 1 ? "," : "",
                  static_cast<int>(animation::param_name(p).size()), animation::param_name(p).data(), frame.pose[p]);
    pose += value;
  }
  pose += "}";
  JsonLine line;
  line.add("local_ns", to_ns(seen))
      .add("server_ns", view.server_ns)
      .add("clock_bound_ns", view.error_bound_ns)
      .add("utterance", frame.utterance)
      .add("position", static_cast<std::int64_t>(frame.position))
      .add("position_ms", sample_rate > 0 ? samples_to_ms(frame.position, sample_rate) : 0.0)
      .add("state", state_name(frame.state))
      .add("phoneme", frame.phoneme ? frame.phoneme->ipa : "")
      .add("viseme", viseme_name(frame.viseme))
      .add("flash", flash)
      .add_raw("pose", pose);
  return line.str();
}

}  // namespace avspeech
