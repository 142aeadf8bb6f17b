#include "client/speechd/module_options.hpp"

#include <iostream>
#include <stdexcept>
#include <vector>

#include <boost/program_options.hpp>

#include "common/options_file.hpp"
#include "common/secret_file.hpp"

namespace avspeech::speechd {

namespace po = boost::program_options;

std::optional<ModuleOptions> read_module_options(int argc, char** argv) {
  ModuleOptions o;
  int answer_timeout_ms = static_cast<int>(o.answer_timeout.count());
  std::size_t max_message_kb = o.max_message_bytes / 1024;
  po::options_description d("sd_avspeech: speech-dispatcher output module speaking through avspeechd\n"
                            "usage: sd_avspeech [CONFIG_FILE] [options]   (speech-dispatcher passes the config file)");
  d.add_options()
      ("help", "this help")
      ("config", po::value<std::string>(), "configuration file of `name = value` lines, as below")
      ("server", po::value(&o.server)->default_value(o.server), "avspeechd's HOST:PORT")
      ("token", po::value(&o.token), "the access token for control clients (better: token-file)")
      ("token-file", po::value(&o.token_file), "a file whose first line is the token")
      ("answer-timeout-ms", po::value(&answer_timeout_ms)->default_value(answer_timeout_ms),
       "how long a message waits for avspeechd (connecting, answering) before it is reported unspeakable")
      ("min-rate-wpm", po::value(&o.min_rate_wpm)->default_value(o.min_rate_wpm), "words per minute at rate -100")
      ("normal-rate-wpm", po::value(&o.normal_rate_wpm)->default_value(o.normal_rate_wpm), "words per minute at rate 0")
      ("max-rate-wpm", po::value(&o.max_rate_wpm)->default_value(o.max_rate_wpm), "words per minute at rate 100")
      ("punctuation-some", po::value(&o.punctuation_some)->default_value(o.punctuation_some),
       "characters spoken by name in punctuation mode \"some\"")
      ("punctuation-most", po::value(&o.punctuation_most)->default_value(o.punctuation_most),
       "characters spoken by name in punctuation mode \"most\"")
      ("max-message-kb", po::value(&max_message_kb)->default_value(max_message_kb),
       "a longer message is refused (speech-dispatcher hears CANT SPEAK)")
      ("log-level", po::value(&o.log_level)->default_value(o.log_level), "debug, info, warning or error (to stderr)");

  // speech-dispatcher starts a module with the path of its configuration as the only argument.
  std::vector<std::string> args(argv, argv + argc);
  if (args.size() >= 2 && !args[1].empty() && args[1][0] != '-') args.insert(args.begin() + 1, "--config");
  std::vector<char*> pointers;
  for (auto& a : args) pointers.push_back(a.data());
  po::variables_map values;
  try {
    if (!read_options(static_cast<int>(pointers.size()), pointers.data(), d, values)) {
      std::cout << d << "\n";
      return std::nullopt;
    }
    if (!o.token_file.empty()) {
      if (!o.token.empty()) throw po::error("give token or token-file, not both");
      o.token = read_secret_file(o.token_file, "token-file");
    }
  } catch (const po::error& e) {
    throw std::runtime_error(e.what());
  }
  if (answer_timeout_ms < 100 || answer_timeout_ms > 60'000) throw std::runtime_error("answer-timeout-ms must be 100..60000");
  if (!(o.min_rate_wpm <= o.normal_rate_wpm && o.normal_rate_wpm <= o.max_rate_wpm && o.min_rate_wpm > 0))
    throw std::runtime_error("the rates must be positive and min-rate-wpm <= normal-rate-wpm <= max-rate-wpm");
  if (max_message_kb < 1 || max_message_kb > 16 * 1024) throw std::runtime_error("max-message-kb must be 1..16384");
  o.answer_timeout = std::chrono::milliseconds(answer_timeout_ms);
  o.max_message_bytes = max_message_kb * 1024;
  return o;
}

}  // namespace avspeech::speechd
