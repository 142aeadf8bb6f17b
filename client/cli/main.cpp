// avspeech: the command-line tool. Offline commands run the speech engine in this process.
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "client/cli/commands.hpp"

int main(int argc, char** argv) {
  using Command = int (*)(const std::vector<std::string>&);
  const std::map<std::string, Command> commands = {
      {"speak", avspeech::cli::speak_command},
      {"render", avspeech::cli::render_command},
      {"voices", avspeech::cli::voices_command},
  };
  const std::string usage =
      "usage: avspeech COMMAND [options]\n"
      "  speak TEXT     play TEXT here and print each phoneme and viseme as it becomes audible\n"
      "  render TEXT    write TEXT's audio (--wav) and timeline (--timeline) without playing\n"
      "  voices         list the installed voices\n"
      "Run `avspeech COMMAND --help` for a command's options.";
  if (argc < 2 || commands.find(argv[1]) == commands.end()) {
    std::cerr << usage << "\n";
    return argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ? 0 : 2;
  }
  try {
    return commands.at(argv[1])(std::vector<std::string>(argv + 2, argv + argc));
  } catch (const std::exception& e) {
    std::cerr << "avspeech: " << e.what() << "\n";
    return 1;
  }
}
