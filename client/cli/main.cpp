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
      {"say", avspeech::cli::say_command},
      {"stop", avspeech::cli::stop_command},
      {"pause", avspeech::cli::pause_command},
      {"resume", avspeech::cli::resume_command},
      {"status", avspeech::cli::status_command},
      {"expression", avspeech::cli::expression_command},
      {"look", avspeech::cli::look_command},
      {"clock", avspeech::cli::clock_command},
      {"calibrate", avspeech::cli::calibrate_command},
      {"fleet", avspeech::cli::fleet_command},
  };
  const std::string usage =
      "usage: avspeech COMMAND [options]\n"
      "  speak TEXT     play TEXT here and print each phoneme and viseme as it becomes audible\n"
      "  render TEXT    write TEXT's audio (--wav) and timeline (--timeline) without playing\n"
      "  voices         list the installed voices (the server's with --server)\n"
      "  say TEXT       ask avspeechd to speak (--wait: until it has been heard)\n"
      "  say --stream   speak standard input as it arrives, as one utterance (some-chat-tool | avspeech say --stream)\n"
      "  say --audio FILE.wav [TRANSCRIPT]\n"
      "                 play audio from elsewhere (a file, - for a pipe) with a face that follows it\n"
      "  stop | pause | resume | status\n"
      "                 control avspeechd and ask what it is doing\n"
      "  expression EMOTION [--intensity N]\n"
      "                 set the faces' emotion: neutral happy sad angry fearful disgusted surprised\n"
      "  look [--yaw DEG] [--pitch DEG]\n"
      "                 turn the faces toward a person (from the face; none: the viewer ahead)\n"
      "  clock          estimate avspeechd's clock from here, as a display does\n"
      "  calibrate [--clicks N] [--interval-ms N]\n"
      "                 play clicks for the displays' flash-and-click calibration (--calibrate)\n"
      "  fleet [--kiosk K | --group G] say TEXT | stop | pause | resume | status | ...\n"
      "                 command kiosks through their MQTT broker (--broker mqtt://HOST)\n"
      "Server commands take --server HOST:PORT (default 127.0.0.1:5710, or $AVSPEECH_SERVER)\n"
      "and --token (or $AVSPEECH_TOKEN).\n"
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
