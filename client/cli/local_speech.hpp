#pragma once
// What the offline commands (speak, render, voices) share: the speech options on the command
// line, and the engine they set up in this process, without a server.
#include <memory>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "common/log.hpp"
#include "common/viseme_mapping.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech::cli {

struct SpeechOptions {
  std::string voice;
  int rate = 175;
  int pitch = 50;
  int volume = 100;
  bool ssml = false;
  std::string data_dir;
  std::string log_level = "info";
};

void add_speech_options(boost::program_options::options_description& description, SpeechOptions& options);
SpeechRequest make_request(const SpeechOptions& options, std::string text);

// The mapping and the engine for this process.
struct LocalSpeech {
  explicit LocalSpeech(const SpeechOptions& options);
  Logger log;
  VisemeMapping mapping;
  std::unique_ptr<SpeechEngine> engine;
};

// Parses `args`; prints usage and returns false on --help or an error (setting `status`).
bool parse_command_line(const std::vector<std::string>& args, const std::string& usage,
                        const boost::program_options::options_description& options,
                        const boost::program_options::positional_options_description& positional, int& status);

}  // namespace avspeech::cli
