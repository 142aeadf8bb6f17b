#include "client/cli/local_speech.hpp"

#include <iostream>

#include "common/data_files.hpp"

namespace po = boost::program_options;

namespace avspeech::cli {

void add_speech_options(po::options_description& d, SpeechOptions& o) {
  d.add_options()
      ("voice", po::value(&o.voice), "voice name, identifier or language code (default en-us)")
      ("rate", po::value(&o.rate)->default_value(175), "words per minute (80..449)")
      ("pitch", po::value(&o.pitch)->default_value(50), "0..100")
      ("volume", po::value(&o.volume)->default_value(100), "0..200")
      ("ssml", po::bool_switch(&o.ssml), "the text is SSML")
      ("data-dir", po::value(&o.data_dir), "directory holding visemes/espeak-ipa.json")
      ("log-level", po::value(&o.log_level)->default_value("info"), "debug, info, warning, error or off");
}

SpeechRequest make_request(const SpeechOptions& o, std::string text) {
  SpeechRequest r;
  r.text = std::move(text);
  r.ssml = o.ssml;
  r.voice = o.voice;
  r.rate_wpm = o.rate;
  r.pitch = o.pitch;
  r.volume = o.volume;
  return r;
}

LocalSpeech::LocalSpeech(const SpeechOptions& options)
    : log("avspeech", parse_log_level(options.log_level).value_or(LogLevel::info)),
      mapping(VisemeMapping::load(find_data_file("visemes/espeak-ipa.json", options.data_dir))),
      engine(std::make_unique<SpeechEngine>(mapping, SpeechEngine::Options{})) {}

bool parse_command_line(const std::vector<std::string>& args, const std::string& usage,
                        const po::options_description& options, const po::positional_options_description& positional,
                        int& status) {
  po::options_description all(options);
  all.add_options()("help,h", "show this help");
  try {
    po::variables_map vm;
    po::store(po::command_line_parser(args).options(all).positional(positional).run(), vm);
    if (vm.count("help")) {
      std::cout << usage << "\n" << all << "\n";
      status = 0;
      return false;
    }
    po::notify(vm);
    return true;
  } catch (const po::error& e) {
    std::cerr << "avspeech: " << e.what() << "\n" << usage << "\n" << all << "\n";
    status = 2;
    return false;
  }
}

}  // namespace avspeech::cli
