#pragma once
// sd_avspeech's configuration: the file speech-dispatcher names when it starts the module
// (/etc/speech-dispatcher/modules/avspeech.conf), in avspeech's `name = value` form, the
// same names also taken on the command line (for tests and by hand).
#include <chrono>
#include <optional>
#include <string>

namespace avspeech::speechd {

struct ModuleOptions {
  std::string server = "127.0.0.1:5710";  // avspeechd's HOST:PORT
  std::string token;                      // or from token_file
  std::string token_file;
  // How long a SPEAK or the INIT waits for avspeechd (connecting, answering) before the
  // module tells speech-dispatcher it cannot speak (or that it loaded without voices).
  std::chrono::milliseconds answer_timeout{3000};
  // speech-dispatcher's rate -100..100 onto words per minute: -100 the slowest, 0 the
  // normal, 100 the fastest.
  int min_rate_wpm = 80, normal_rate_wpm = 175, max_rate_wpm = 449;
  // The characters spoken by name in speech-dispatcher's punctuation modes "some" and "most"
  // ("all" speaks every one, "none" none).
  std::string punctuation_some = "@#$%^&*+=_|~";
  std::string punctuation_most = "@#$%^&*+=_|~/\\<>[]{}()\"'`";
  std::size_t max_message_bytes = 1 << 20;  // a longer SPEAK cannot be spoken
  std::string log_level = "info";
};

// From argv: a first argument that is not an option names the configuration file (as
// speech-dispatcher starts a module: `sd_avspeech /etc/speech-dispatcher/modules/avspeech.conf`).
// Returns nullopt after --help. Throws std::runtime_error with the reason on a bad option.
std::optional<ModuleOptions> read_module_options(int argc, char** argv);

}  // namespace avspeech::speechd
