#include "bench/render/render_options.hpp"

#include <sstream>
#include <stdexcept>

namespace avspeech::bench {
namespace {

// "640x480,1920x1080"
std::vector<std::pair<int, int>> parse_sizes(const std::string& text) {
  std::vector<std::pair<int, int>> sizes;
  std::istringstream items(text);
  for (std::string item; std::getline(items, item, ',');) {
    const auto x = item.find('x');
    if (x == std::string::npos) throw std::invalid_argument("size \"" + item + "\" is not WIDTHxHEIGHT");
    const int w = std::stoi(item.substr(0, x)), h = std::stoi(item.substr(x + 1));
    if (w < 16 || h < 16) throw std::invalid_argument("size \"" + item + "\" is below 16x16");
    sizes.emplace_back(w, h);
  }
  if (sizes.empty()) throw std::invalid_argument("--sizes is empty");
  return sizes;
}

}  // namespace

std::string parse_render_options(const std::vector<std::string>& args, RenderOptions& options) {
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& name = args[i];
      if (i + 1 >= args.size()) return name + " needs a value";
      const std::string& value = args[++i];
      if (name == "--frames") {
        options.frames = std::stoi(value);
        if (options.frames < 1) return "--frames must be at least 1";
      } else if (name == "--sizes") {
        options.sizes = parse_sizes(value);
      } else if (name == "--json") {
        options.json_path = value;
      } else if (name == "--data-dir") {
        options.data_dir = value;
      } else if (name == "--timeline") {
        options.timeline_path = value;
      } else {
        return "unknown option " + name;
      }
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  return {};
}

}  // namespace avspeech::bench
