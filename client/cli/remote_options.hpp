#pragma once
// What the commands that talk to avspeechd share: where it is, the token, how long to wait
// for an answer; and the voice options of `say`, which Speak and OpenStream take alike.
#include <chrono>
#include <string>

#include <boost/program_options.hpp>

#include "client/net/server_connection.hpp"

namespace avspeech::cli {

struct RemoteOptions {
  std::string server;
  std::string token;
  int timeout_ms = 5000;
  std::chrono::milliseconds timeout() const { return std::chrono::milliseconds(timeout_ms); }
};

// --server (or $AVSPEECH_SERVER), --token (or $AVSPEECH_TOKEN), --timeout-ms.
void add_remote_options(boost::program_options::options_description& description, RemoteOptions& options);
ServerConnection::Options connection_options(const RemoteOptions& remote, const std::string& name);

// How a text is spoken; what is left unset is the server's default.
struct VoiceOptions {
  std::string voice;
  int rate = 0, pitch = -1, volume = -1;
  bool ssml = false, interrupt = false;
};

void add_voice_options(boost::program_options::options_description& description, VoiceOptions& options);

// Fills the fields that v1::Speak and v1::OpenStream both have, under the same names.
template <class Message>
void set_voice_fields(const VoiceOptions& o, Message& message) {
  message.set_ssml(o.ssml);
  message.set_voice(o.voice);
  message.set_interrupt(o.interrupt);
  if (o.rate > 0) message.set_rate(o.rate);
  if (o.pitch >= 0) message.set_pitch(o.pitch);
  if (o.volume >= 0) message.set_volume(o.volume);
}

// One message as a JSON line on standard output.
void print(const google::protobuf::Message& message);

}  // namespace avspeech::cli
