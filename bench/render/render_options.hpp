#pragma once
// The render benchmark's command line.
#include <string>
#include <utility>
#include <vector>

namespace avspeech::bench {

struct RenderOptions {
  int frames = 600;  // frames per (size, motion mode), a 60 fps walk through the timeline
  std::vector<std::pair<int, int>> sizes = {{640, 480}, {1920, 1080}};
  std::string json_path;
  std::string data_dir;
  std::string timeline_path;
};

// Parses the arguments after the program name; returns an error message, empty when fine.
std::string parse_render_options(const std::vector<std::string>& args, RenderOptions& options);

}  // namespace avspeech::bench
