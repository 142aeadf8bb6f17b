// The scripting commands: they talk to a running avspeechd and print what it answers as
// JSON lines (the protocol's own canonical JSON). Exit status 0 = it worked.
#include <cstdlib>
#include <iostream>

#include "client/cli/commands.hpp"
#include "client/cli/local_speech.hpp"
#include "client/net/server_connection.hpp"

namespace po = boost::program_options;

namespace avspeech::cli {
namespace {

struct RemoteOptions {
  std::string server;
  std::string token;
  int timeout_ms = 5000;
};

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
  o.timeout = std::chrono::milliseconds(remote.timeout_ms);
  return o;
}

void print(const google::protobuf::Message& m) { std::cout << to_json(m) << std::endl; }

// Sends one request and prints its answer; 0 when it was a Result.
int simple_request(const std::vector<std::string>& args, const std::string& usage, v1::Request request) {
  RemoteOptions remote;
  po::options_description options("options");
  add_remote_options(options, remote);
  int status = 0;
  if (!parse_command_line(args, usage, options, {}, status)) return status;
  ServerConnection connection(remote.server, connection_options(remote, "avspeech"));
  const auto id = connection.send(std::move(request));
  const v1::Envelope answer = connection.await_answer(id, std::chrono::milliseconds(remote.timeout_ms));
  print(answer);
  return answer.has_result() ? 0 : 1;
}

// Prints the utterance's events until it has been heard to the end (or cancelled, or failed);
// `early` are messages that arrived with the answer. Returns the exit status.
int wait_until_heard(ServerConnection& connection, std::uint64_t utterance, const std::vector<v1::Envelope>& early) {
  const auto finished = [&](const v1::Envelope& e) -> std::optional<int> {
    if (!e.has_utterance_event() || e.utterance_event().utterance() != utterance) return std::nullopt;
    print(e);
    switch (e.utterance_event().kind()) {
      case v1::UtteranceEvent::FINISHED: return 0;
      case v1::UtteranceEvent::CANCELLED:
      case v1::UtteranceEvent::FAILED: return 1;
      default: return std::nullopt;
    }
  };
  for (const auto& e : early)
    if (auto done = finished(e)) return *done;
  for (;;) {
    // Speech can be long: wait as long as events keep the connection alive.
    const auto message = connection.receive(std::chrono::hours(24));
    if (!message) return 1;
    if (auto done = finished(*message)) return *done;
  }
}

}  // namespace

int say_command(const std::vector<std::string>& args) {
  RemoteOptions remote;
  std::string text, voice;
  int rate = 0, pitch = -1, volume = -1;
  bool ssml = false, interrupt = false, wait = false;
  po::options_description options("say options");
  add_remote_options(options, remote);
  options.add_options()
      ("text", po::value(&text)->required(), "the text (or SSML with --ssml)")
      ("voice", po::value(&voice), "voice name, identifier or language code")
      ("rate", po::value(&rate), "words per minute (80..449)")
      ("pitch", po::value(&pitch), "0..100")
      ("volume", po::value(&volume), "0..200")
      ("ssml", po::bool_switch(&ssml), "the text is SSML")
      ("interrupt", po::bool_switch(&interrupt), "stop what is playing and clear the queue first")
      ("wait", po::bool_switch(&wait), "print the utterance's events until it has been heard to the end");
  po::positional_options_description positional;
  positional.add("text", 1);
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech say TEXT [options]", options, positional, status)) return status;

  ServerConnection connection(remote.server, connection_options(remote, "avspeech say"));
  v1::Request request;
  auto* speak = request.mutable_speak();
  speak->set_text(text);
  speak->set_ssml(ssml);
  speak->set_voice(voice);
  speak->set_interrupt(interrupt);
  if (rate > 0) speak->set_rate(rate);
  if (pitch >= 0) speak->set_pitch(pitch);
  if (volume >= 0) speak->set_volume(volume);
  const auto id = connection.send(request);
  std::vector<v1::Envelope> early_events;
  const v1::Envelope answer = connection.await_answer(id, std::chrono::milliseconds(remote.timeout_ms),
                                                      [&](const v1::Envelope& e) { early_events.push_back(e); });
  print(answer);
  if (!answer.has_result()) return 1;
  if (!wait) return 0;
  return wait_until_heard(connection, answer.result().speak().utterance(), early_events);
}

int calibrate_command(const std::vector<std::string>& args) {
  RemoteOptions remote;
  unsigned clicks = 0, interval_ms = 0;
  bool interrupt = false, no_wait = false;
  po::options_description options("calibrate options");
  add_remote_options(options, remote);
  options.add_options()
      ("clicks", po::value(&clicks)->default_value(0), "how many clicks (0 = the server's default, 10)")
      ("interval-ms", po::value(&interval_ms)->default_value(0), "time between clicks (0 = the server's default, 1000)")
      ("interrupt", po::bool_switch(&interrupt), "stop what is playing and clear the queue first")
      ("no-wait", po::bool_switch(&no_wait), "return once the clicks are queued");
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech calibrate [--clicks N] [--interval-ms N] [options]\n"
                                "Plays calibration clicks; displays started with --calibrate flash on each.",
                          options, {}, status))
    return status;
  ServerConnection connection(remote.server, connection_options(remote, "avspeech calibrate"));
  v1::Request request;
  request.mutable_calibrate()->set_clicks(clicks);
  request.mutable_calibrate()->set_interval_ms(interval_ms);
  request.mutable_calibrate()->set_interrupt(interrupt);
  std::vector<v1::Envelope> early_events;
  const v1::Envelope answer = connection.await_answer(connection.send(request), std::chrono::milliseconds(remote.timeout_ms),
                                                      [&](const v1::Envelope& e) { early_events.push_back(e); });
  print(answer);
  if (!answer.has_result()) return 1;
  if (no_wait) return 0;
  return wait_until_heard(connection, answer.result().calibrate().utterance(), early_events);
}

int stop_command(const std::vector<std::string>& args) {
  v1::Request r;
  r.mutable_stop();
  return simple_request(args, "usage: avspeech stop [--server HOST:PORT]", r);
}

int pause_command(const std::vector<std::string>& args) {
  v1::Request r;
  r.mutable_pause();
  return simple_request(args, "usage: avspeech pause [--server HOST:PORT]", r);
}

int resume_command(const std::vector<std::string>& args) {
  v1::Request r;
  r.mutable_resume();
  return simple_request(args, "usage: avspeech resume [--server HOST:PORT]", r);
}

int status_command(const std::vector<std::string>& args) {
  v1::Request r;
  r.mutable_get_status();
  return simple_request(args, "usage: avspeech status [--server HOST:PORT]", r);
}

int remote_voices_command(const std::vector<std::string>& args) {
  v1::Request r;
  r.mutable_list_voices();
  return simple_request(args, "usage: avspeech voices --server HOST:PORT", r);
}

int expression_command(const std::vector<std::string>& args) {
  RemoteOptions remote;
  std::string emotion;
  int intensity = 100;
  po::options_description options("expression options");
  add_remote_options(options, remote);
  options.add_options()
      ("emotion", po::value(&emotion)->required(), "neutral, happy, sad, angry, fearful, disgusted or surprised")
      ("intensity", po::value(&intensity)->default_value(100), "0..100 percent");
  po::positional_options_description positional;
  positional.add("emotion", 1);
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech expression EMOTION [--intensity N]", options, positional, status))
    return status;
  std::string name = "EMOTION_" + emotion;
  for (auto& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  v1::Emotion value;
  if (!v1::Emotion_Parse(name, &value) || intensity < 0 || intensity > 100) {
    std::cerr << "avspeech expression: unknown emotion \"" << emotion << "\" or intensity outside 0..100\n";
    return 2;
  }
  ServerConnection connection(remote.server, connection_options(remote, "avspeech"));
  v1::Request r;
  r.mutable_set_expression()->set_emotion(value);
  r.mutable_set_expression()->set_intensity_percent(static_cast<std::uint32_t>(intensity));
  const auto id = connection.send(r);
  const v1::Envelope answer = connection.await_answer(id, std::chrono::milliseconds(remote.timeout_ms));
  print(answer);
  return answer.has_result() ? 0 : 1;
}

}  // namespace avspeech::cli
