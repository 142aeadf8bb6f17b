#include "client/cli/remote_options.hpp"

#include <cstdlib>
#include <iostream>

namespace po = boost::program_options;

namespace avspeech::cli {

void add_remote_options(po::options_description& d, RemoteOptions& o) {
  const char* server = std::getenv("AVSPEECH_SERVER");
  const char* token = std::getenv("AVSPEECH_TOKEN");
  d.add_options()
      ("server", po::value(&o.server)->default_value(server ? server : "127.0.0.1:5710"),
       "avspeechd address HOST:PORT (or $AVSPEECH_SERVER)")
      ("token", po::value(&o.token)->default_value(token ? token : "", ""), "access token (or $AVSPEECH_TOKEN)")
      ("timeout-ms", po::value(&o.timeout_ms)->default_value(5000), "how long to wait for an answer");
}

ServerConnection::Options connection_options(const RemoteOptions& remote, const std::string& name) {
  ServerConnection::Options o;
  o.name = name;
  o.token = remote.token;
  o.timeout = remote.timeout();
  return o;
}

void add_voice_options(po::options_description& d, VoiceOptions& o) {
  d.add_options()
      ("voice", po::value(&o.voice), "voice name, identifier or language code")
      ("rate", po::value(&o.rate), "words per minute (80..449)")
      ("pitch", po::value(&o.pitch), "0..100")
      ("volume", po::value(&o.volume), "0..200")
      ("ssml", po::bool_switch(&o.ssml), "the text is SSML")
      ("interrupt", po::bool_switch(&o.interrupt), "stop what is playing and clear the queue first");
}

void print(const google::protobuf::Message& m) { std::cout << to_json(m) << std::endl; }

}  // namespace avspeech::cli
