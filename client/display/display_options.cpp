#include "client/display/display_options.hpp"

#include <iostream>

#include "client/display/frame_pacer.hpp"
#include "client/display/snapshots.hpp"
#include "common/options_file.hpp"

namespace po = boost::program_options;

namespace avspeech {
namespace {

std::string stalls_help() {
  return "pause " + std::to_string(display::FramePacer::kShortestStall.count()) + "-" +
         std::to_string(display::FramePacer::kLongestStall.count()) +
         " ms before every frame at random, as long as the patent's frames take";
}

std::string snapshot_every_help() {
  return "headless: save a PNG into this directory every " +
         std::to_string(display::PeriodicSnapshots::kPeriod.count()) + " s";
}

}  // namespace

bool parse_display_options(int argc, char** argv, DisplayOptions& o, int& status) {
  std::vector<std::string> snapshots;
  std::string config;
  po::options_description d("avspeech-display options (the config file takes the same names)");
  d.add_options()
      ("help,h", "show this help")
      ("config", po::value(&config), "read options from this file (command line wins)")
      ("server", po::value(&o.server)->default_value(o.server), "avspeechd address HOST:PORT")
      ("token", po::value(&o.token),
       "access token, if the server wants one from displays; with --calibrate the display asks for clicks itself")
      ("name", po::value(&o.name)->default_value(o.name), "name shown in the server's log")
      ("headless", po::bool_switch(&o.headless), "draw offscreen (software rendering), for machines without a screen")
      ("fullscreen", po::bool_switch(&o.fullscreen),
       "full screen, cursor hidden, screensaver inhibited (kiosks); key f toggles it, q or Esc quits")
      ("width", po::value(&o.width)->default_value(o.width), "window or image width")
      ("height", po::value(&o.height)->default_value(o.height), "window or image height")
      ("fps", po::value(&o.fps)->default_value(DisplayOptions::kScreenRefresh),
       "frames per second; -1 = the screen's refresh (vsync, 60 when headless); 0 = uncapped, as fast as it can "
       "(a whole core when headless)")
      ("display-latency-ms", po::value(&o.display_latency_ms)->default_value(-1),
       "time from drawing a frame to it being seen; default one frame period")
      ("simulate-stalls", po::bool_switch(&o.simulate_stalls), stalls_help().c_str())
      ("motion", po::value(&o.motion)->default_value(o.motion), "step, linear, cosine, spring or coarticulation")
      ("still", po::bool_switch(&o.still),
       "keep the head and eyes straight ahead, blinks on the rest schedule (no head motion, gaze or blinks in pauses)")
      ("face", po::value(&o.face), "the face: a name in faces/ (default, photo) or a face data file (default: the default face)")
      ("data-dir", po::value(&o.data_dir), "directory holding faces/ and visemes/")
      ("frame-log", po::value(&o.frame_log), "write one JSON line per frame to this file")
      ("snapshot", po::value(&snapshots)->composing(), "AUDIO_MS=FILE.png: save the frame for that audio position")
      ("snapshot-every", po::value(&o.snapshot_every), snapshot_every_help().c_str())
      ("duration", po::value(&o.duration_s)->default_value(0), "exit after this many seconds (0 = never)")
      ("captions", po::bool_switch(&o.captions), "show the sentence with the current word highlighted (key c)")
      ("lipreading", po::bool_switch(&o.lipreading), "show the current phoneme and viseme (key l)")
      ("status", po::bool_switch(&o.status), "show fps, clock offset, round trip and connection (key s)")
      ("font", po::value(&o.font)->default_value(o.font), "TrueType font for captions and the status line")
      ("seed", po::value(&o.seed)->default_value(0), "random seed for --simulate-stalls (0 = random)")
      ("calibrate", po::bool_switch(&o.calibrate),
       "calibration mode: flash white on each calibration click (avspeech calibrate, or asked for itself with "
       "--token); Up/Down change --display-latency-ms by 5 ms")
      ("flash-ms", po::value(&o.flash_ms)->default_value(o.flash_ms), "calibration mode: how long each flash lasts")
      ("calibration-clicks", po::value(&o.calibration_clicks)->default_value(o.calibration_clicks),
       "calibration mode with --token: clicks asked for at a time")
      ("calibration-interval-ms", po::value(&o.calibration_interval_ms)->default_value(o.calibration_interval_ms),
       "calibration mode with --token: time between clicks")
      ("log-level", po::value(&o.log_level)->default_value("info"), "debug, info, warning, error or off");
  try {
    po::variables_map vm;
    if (!read_options(argc, argv, d, vm)) {
      std::cout << "usage: avspeech-display [options]\n" << d << "\n";
      status = 0;
      return false;
    }
    for (const auto& s : snapshots) {
      const auto eq = s.find('=');
      if (eq == std::string::npos) throw po::error("--snapshot wants AUDIO_MS=FILE.png, not \"" + s + "\"");
      o.snapshots.push_back({std::stod(s.substr(0, eq)), s.substr(eq + 1)});
    }
    if (o.width < 16 || o.height < 16 || o.width > 16384 || o.height > 16384)
      throw po::error("the picture must be 16x16 to 16384x16384");
    // Doubles become integer nanoseconds and samples: beyond these (or NaN) they would overflow.
    const auto in_range = [](const char* name, double value, double lo, double hi) {
      if (!(value >= lo && value <= hi))
        throw po::error(std::string(name) + " must be " + std::to_string(static_cast<long long>(lo)) + ".." +
                        std::to_string(static_cast<long long>(hi)));
    };
    if (!(o.flash_ms > 0 && o.flash_ms <= 10'000)) throw po::error("--flash-ms must be positive, at most 10000");
    if (o.display_latency_ms >= 0 || o.display_latency_ms != o.display_latency_ms)
      in_range("--display-latency-ms", o.display_latency_ms, 0, 5000);
    in_range("--duration", o.duration_s, 0, 1e8);
    in_range("--fps", o.fps, DisplayOptions::kScreenRefresh, 1000);
    for (const auto& shot : o.snapshots) in_range("--snapshot's AUDIO_MS", shot.audio_ms, 0, 1e9);
  } catch (const std::exception& e) {
    std::cerr << "avspeech-display: " << e.what() << "\n" << d << "\n";
    status = 2;
    return false;
  }
  return true;
}

}  // namespace avspeech
