// avspeech voices: lists the installed eSpeak NG voices as JSON lines.
#include <iostream>

#include "client/cli/commands.hpp"
#include "client/cli/local_speech.hpp"
#include "common/json_line.hpp"

namespace avspeech::cli {

int voices_command(const std::vector<std::string>& args) {
  for (const auto& a : args)
    if (a == "--server" || a.rfind("--server=", 0) == 0) return remote_voices_command(args);
  SpeechOptions speech;
  boost::program_options::options_description options("voices options");
  add_speech_options(options, speech);
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech voices", options, {}, status)) return status;
  LocalSpeech local(speech);
  for (const VoiceInfo& v : local.engine->voices()) {
    std::string languages;
    for (const auto& l : v.languages) languages += (languages.empty() ? "" : ",") + json_quote(l);
    std::cout << JsonLine()
                     .add("name", v.name)
                     .add("identifier", v.identifier)
                     .add_raw("languages", "[" + languages + "]")
                     .add("gender", gender_name(v.gender))
                     .str()
              << "\n";
  }
  return 0;
}

}  // namespace avspeech::cli
