// The scripting commands: they talk to a running avspeechd and print what it answers as
// JSON lines (the protocol's own canonical JSON). Exit status 0 = it worked.
#include <iostream>
#include <optional>

#include "client/cli/audio_sender.hpp"
#include "client/cli/commands.hpp"
#include "client/cli/local_speech.hpp"
#include "client/cli/remote_options.hpp"
#include "client/cli/stdin_stream.hpp"
#include "client/cli/utterance_events.hpp"

namespace po = boost::program_options;

namespace avspeech::cli {
namespace {

// Sends one request and prints its answer; 0 when it was a Result.
// Sends `request`, prints its answer; 0 when it worked.
int request_and_print(const RemoteOptions& remote, v1::Request request) {
  ServerConnection connection(remote.server, connection_options(remote, "avspeech"));
  const auto id = connection.send(std::move(request));
  const v1::Envelope answer = connection.await_answer(id, remote.timeout());
  print(answer);
  return answer.has_result() ? 0 : 1;
}

int simple_request(const std::vector<std::string>& args, const std::string& usage, v1::Request request) {
  RemoteOptions remote;
  po::options_description options("options");
  add_remote_options(options, remote);
  int status = 0;
  if (!parse_command_line(args, usage, options, {}, status)) return status;
  return request_and_print(remote, std::move(request));
}

// Sends `request` and returns its answer; messages that come before it go to `early`.
v1::Envelope ask(ServerConnection& connection, const v1::Request& request, const RemoteOptions& remote,
                 std::vector<v1::Envelope>& early) {
  return connection.await_answer(connection.send(request), remote.timeout(),
                                 [&](const v1::Envelope& e) { early.push_back(e); });
}

}  // namespace

int say_command(const std::vector<std::string>& args) {
  RemoteOptions remote;
  VoiceOptions voice;
  std::string text;
  AudioOptions audio_options;
  bool wait = false, stream = false, words = false;
  po::options_description options("say options");
  add_remote_options(options, remote);
  add_voice_options(options, voice);
  options.add_options()
      ("text", po::value(&text), "the text (or SSML with --ssml); with --stream, a first fragment")
      ("stream", po::bool_switch(&stream), "speak standard input as it arrives, as one utterance, until its end "
       "(waits as --wait does)")
      ("wait", po::bool_switch(&wait), "print the utterance's events until it has been heard to the end")
      ("words", po::bool_switch(&words), "with --wait or --stream: also print an event for every word heard");
  add_audio_options(options, audio_options,
                    "play this audio instead (a WAV file, or - for standard input) with a face that "
                    "follows it; TEXT, if given, is its transcript (waits as --wait does)");
  po::positional_options_description positional;
  positional.add("text", 1);
  int status = 0;
  const std::string usage =
      "usage: avspeech say TEXT [options]\n       some-chat-tool | avspeech say --stream [options]\n"
      "       avspeech say --audio FILE.wav [TRANSCRIPT] [options]\n"
      "       parec --rate 16000 --channels 1 | avspeech say --audio - --audio-format 16000 [options]";
  if (!parse_command_line(args, usage, options, positional, status)) return status;
  std::optional<AudioInput> audio;
  if (!audio_options.path.empty()) {
    try {
      audio.emplace(audio_options.path, audio_options.format);
    } catch (const std::exception& e) {
      std::cerr << "avspeech say: " << e.what() << "\n";
      return 2;
    }
  }
  if (text.empty() && !stream && !audio) {
    std::cerr << "avspeech say: no text (give TEXT, or --stream to read standard input)\n" << usage << "\n";
    return 2;
  }

  ServerConnection connection(remote.server, connection_options(remote, "avspeech say"));
  std::vector<v1::Envelope> early_events;
  if (words && (wait || stream || audio)) {
    v1::Request subscribe;
    subscribe.mutable_subscribe()->set_words(true);
    const v1::Envelope answer = ask(connection, subscribe, remote, early_events);
    if (!answer.has_result()) {
      print(answer);
      return refused(answer);
    }
  }
  v1::Request request;
  if (audio) {
    v1::OpenAudio& open = *request.mutable_open_audio();
    open.mutable_format()->set_sample_rate(audio->format().sample_rate);
    open.mutable_format()->set_channels(static_cast<std::uint32_t>(audio->format().channels));
    open.mutable_format()->set_encoding(audio->format().encoding == PcmFormat::Encoding::f32le ? v1::AudioFormat::F32LE
                                                                                              : v1::AudioFormat::S16LE);
    open.set_transcript(text);
    open.set_ssml(voice.ssml);
    open.set_voice(voice.voice);
    open.set_interrupt(voice.interrupt);
    if (audio_options.look_ahead_ms > 0) open.set_look_ahead_ms(audio_options.look_ahead_ms);
  } else if (stream) {
    set_voice_fields(voice, *request.mutable_open_stream());
    request.mutable_open_stream()->set_text(text);
  } else {
    set_voice_fields(voice, *request.mutable_speak());
    request.mutable_speak()->set_text(text);
  }
  const v1::Envelope answer = ask(connection, request, remote, early_events);
  print(answer);
  if (!answer.has_result()) return refused(answer);
  if (audio) return send_audio(connection, *audio, answer.result().audio().utterance(), early_events, remote.timeout());
  if (stream) return stream_standard_input(connection, answer.result().stream().utterance(), early_events, remote.timeout());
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
  const v1::Envelope answer = ask(connection, request, remote, early_events);
  print(answer);
  if (!answer.has_result()) return refused(answer);
  if (no_wait) return 0;
  return wait_until_heard(connection, answer.result().calibrate().utterance(), early_events);
}

int stop_command(const std::vector<std::string>& args) {
  RemoteOptions remote;
  std::uint64_t utterance = 0;
  po::options_description options("stop options");
  add_remote_options(options, remote);
  options.add_options()("utterance", po::value(&utterance)->default_value(0),
                        "stop this utterance alone (its id, as `say` prints it); 0: all of them");
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech stop [--utterance ID] [--server HOST:PORT]", options, {}, status))
    return status;
  v1::Request r;
  r.mutable_stop()->set_utterance(utterance);
  return request_and_print(remote, std::move(r));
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
  v1::Request r;
  r.mutable_set_expression()->set_emotion(value);
  r.mutable_set_expression()->set_intensity_percent(static_cast<std::uint32_t>(intensity));
  return request_and_print(remote, std::move(r));
}

int look_command(const std::vector<std::string>& args) {
  RemoteOptions remote;
  double yaw = 0, pitch = 0;
  po::options_description options("look options");
  add_remote_options(options, remote);
  options.add_options()
      ("yaw", po::value(&yaw)->default_value(0), "degrees to the face's own left (negative: its right), -60..60")
      ("pitch", po::value(&pitch)->default_value(0), "degrees up (negative: down), -40..40");
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech look [--yaw DEG] [--pitch DEG]   (none: at the viewer)", options, {},
                          status))
    return status;
  v1::Request r;
  r.mutable_look()->set_yaw_deg(yaw);
  r.mutable_look()->set_pitch_deg(pitch);
  return request_and_print(remote, std::move(r));
}

}  // namespace avspeech::cli
