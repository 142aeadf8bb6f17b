#include "common/options_file.hpp"

#include <fstream>

namespace po = boost::program_options;

namespace avspeech {

bool read_options(int argc, char** argv, const po::options_description& options, po::variables_map& values,
                  const std::string& config_option) {
  po::store(po::parse_command_line(argc, argv, options), values);
  if (values.count("help")) return false;
  if (values.count(config_option)) {
    const auto path = values[config_option].as<std::string>();
    std::ifstream file(path);
    if (!file) throw po::error("cannot read config file " + path);
    // Stored second: program_options keeps the first value stored, the command line's.
    po::store(po::parse_config_file(file, options), values);
  }
  po::notify(values);
  return true;
}

}  // namespace avspeech
