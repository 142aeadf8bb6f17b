#pragma once
// avspeech-display's options: the same names on the command line and in the config file
// (`name = value` lines, see deploy/avspeech-display.conf); the command line wins.
#include <string>
#include <vector>

namespace avspeech {

struct Snapshot {
  double audio_ms = 0;  // of the current utterance
  std::string path;
};

struct DisplayOptions {
  std::string server = "127.0.0.1:5710";
  std::string token;
  std::string name = "avspeech-display";
  bool headless = false;
  bool fullscreen = false;
  int width = 640, height = 480;
  // Frames per second: kScreenRefresh follows the screen (vsync; 60 when headless), 0 draws
  // as fast as it can.
  static constexpr int kScreenRefresh = -1;
  int fps = kScreenRefresh;
  double display_latency_ms = -1;   // < 0: one frame period
  bool simulate_stalls = false;     // random pauses between frames, as long as the patent's frames take (FramePacer)
  std::string motion = "coarticulation";
  bool still = false;  // the face's life off: no head motion or gaze, blinks on the rest schedule
  std::string face;                 // face data file; empty = data/faces/default.json
  std::string data_dir;
  std::string frame_log;            // one JSON line per frame
  std::vector<Snapshot> snapshots;  // --snapshot AUDIO_MS=FILE.png
  std::string snapshot_every;       // headless: DIR to save a PNG every few seconds
  double duration_s = 0;            // stop after this long (0 = run until closed)
  bool captions = false, lipreading = false, status = false;
  std::string font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";  // fonts-dejavu-core
  std::string log_level = "info";
  unsigned seed = 0;                // for the stalls; 0 = random
  // --calibrate: a white flash on each calibration click; Up/Down change the display latency.
  bool calibrate = false;
  double flash_ms = 100;            // how long each flash lasts (in audio time)
  unsigned calibration_clicks = 10;       // asked for at a time (with --token)
  unsigned calibration_interval_ms = 1000;
};

// Returns false after printing help or an error (`status` then holds the exit status).
bool parse_display_options(int argc, char** argv, DisplayOptions& options, int& status);

}  // namespace avspeech
