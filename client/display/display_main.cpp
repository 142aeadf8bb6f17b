// avspeech-display: a talking face that follows avspeechd's speech on every frame (see
// frame_loop.hpp for what one frame does). The network thread (ServerLink) feeds the display
// engine in the speech state (protocol, model, composition: client/engine/); the main thread
// draws.
#include <filesystem>

#include "client/display/display_options.hpp"
#include "client/display/frame_loop.hpp"
#include "client/display/screen.hpp"
#include "client/display/server_link.hpp"
#include "common/data_files.hpp"

namespace {

using namespace avspeech;

int run(const DisplayOptions& o, Logger& log) {
  const auto face_path = animation::FaceModel::find(o.face, o.data_dir);
  const ServerLink::Options link_options{.server = o.server,
                                         .token = o.token,
                                         .name = o.name,
                                         .retry = {},
                                         .calibration_clicks = o.calibrate ? o.calibration_clicks : 0u,
                                         .calibration_interval = std::chrono::milliseconds(o.calibration_interval_ms)};
  SpeechState state(animation::FaceModel::load(face_path, o.data_dir), display_engine_config(link_options, o.motion, o.still));
  ServerLink link(link_options, state, log);
  const display::FaceLook look = display::look_of(state.face());
  display::Screen screen(o, look, log);
  display::FrameLoop(o, look, state.composer(), state, screen, log).run();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  avspeech::DisplayOptions options;
  int status = 0;
  if (!avspeech::parse_display_options(argc, argv, options, status)) return status;
  avspeech::Logger log("avspeech-display", avspeech::parse_log_level(options.log_level).value_or(avspeech::LogLevel::info));
  try {
    return run(options, log);
  } catch (const std::exception& e) {
    log.error(e.what());
    return 1;
  }
}
