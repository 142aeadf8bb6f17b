// sd_avspeech, the speech-dispatcher output module, on its own: this test plays
// speech-dispatcher's part of the output-module protocol on the module's standard input,
// against a real avspeechd, and reads what the module answers and reports. The real
// speech-dispatcher drives it in test_speech_dispatcher.cpp.
// ctest-labels: speechd
#include <catch2/catch.hpp>

#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "client/net/server_connection.hpp"
#include "client/speechd/module_protocol.hpp"
#include "client/speechd/voice_settings.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/piped_process.hpp"
#include "tests/support/server_process.hpp"

using namespace std::chrono_literals;
using avspeech::test::PipedProcess;
using avspeech::test::ServerProcess;

namespace {

// The module under test, with a cursor over what it has written.
class Module {
 public:
  explicit Module(const std::string& server, std::vector<std::string> extra = {}) : process_(arguments(server, extra)) {}

  void send(const std::string& lines) { REQUIRE(process_.write(lines)); }

  // The next line the module writes, waiting up to `limit`; empty if none came.
  std::string next_line(std::chrono::milliseconds limit = 10s) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    for (;;) {
      const std::string out = process_.out();
      const auto end = out.find('\n', read_);
      if (end != std::string::npos) {
        std::string line = out.substr(read_, end - read_);
        read_ = end + 1;
        return line;
      }
      if (std::chrono::steady_clock::now() > deadline) return "";
      std::this_thread::sleep_for(5ms);
    }
  }
  // Lines up to and including the first that starts with `prefix`.
  std::vector<std::string> lines_until(const std::string& prefix, std::chrono::milliseconds limit = 10s) {
    std::vector<std::string> lines;
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string line = next_line(deadline - std::chrono::steady_clock::now() > 0s
                                             ? std::chrono::duration_cast<std::chrono::milliseconds>(
                                                   deadline - std::chrono::steady_clock::now())
                                             : 0ms);
      if (line.empty()) break;
      lines.push_back(line);
      if (line.rfind(prefix, 0) == 0) return lines;
    }
    FAIL("no line starting with \"" << prefix << "\"; got: " << joined(lines) << "\nstderr: " << process_.err());
    return lines;
  }
  void init() {
    send("INIT\n");
    const auto lines = lines_until("299 ");
    CHECK(lines.front().rfind("299-", 0) == 0);
  }
  int quit() {
    send("QUIT\n");
    CHECK(next_line() == "210 OK QUIT");
    return process_.wait(10s);
  }
  PipedProcess& process() { return process_; }

  static std::string joined(const std::vector<std::string>& lines) {
    std::string s;
    for (const auto& l : lines) s += (s.empty() ? "" : " | ") + l;
    return s;
  }

 private:
  static std::vector<std::string> arguments(const std::string& server, const std::vector<std::string>& extra) {
    std::vector<std::string> a{AVSPEECH_SPEECHD_MODULE, "--server", server, "--answer-timeout-ms", "3000"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }

  PipedProcess process_;
  std::size_t read_ = 0;
};

std::string speak_block(const std::string& ssml, const std::string& command = "SPEAK") {
  return command + "\n" + ssml + "\n.\n";
}

// What the module reported for one message: every line up to its last event.
std::vector<std::string> speak(Module& m, const std::string& ssml) {
  m.send(speak_block(ssml));
  CHECK(m.next_line() == "202 OK RECEIVING MESSAGE");
  CHECK(m.next_line() == "200 OK SPEAKING");
  std::vector<std::string> events;
  for (;;) {
    const std::string line = m.next_line(20s);
    REQUIRE(!line.empty());
    events.push_back(line);
    if (line == "702 END" || line == "703 STOP" || line == "704 PAUSE") return events;
  }
}

// After INIT, a message long enough to be stopped while it is heard, up to its BEGIN.
void start_long_message(Module& m) {
  m.init();
  m.send(speak_block("<speak>This is a long sentence that goes on for quite a while, so that there is time to stop "
                     "it before it ends, and it would take many seconds to say all of it.</speak>"));
  CHECK(m.next_line() == "202 OK RECEIVING MESSAGE");
  CHECK(m.next_line() == "200 OK SPEAKING");
  CHECK(m.next_line() == "701 BEGIN");
}

}  // namespace

TEST_CASE("the command reader: blocks end at a lone dot, an escaping dot goes, a long message is cut but read to its end") {
  using namespace avspeech::speechd;
  CommandReader reader(16);
  auto step = reader.line("SPEAK");
  CHECK(step.reply == "202 OK RECEIVING MESSAGE\n");
  CHECK_FALSE(step.command);
  CHECK_FALSE(reader.line("<speak>").command);
  CHECK_FALSE(reader.line("..x").command);  // a line of its own that began with a dot
  step = reader.line(".");
  REQUIRE(step.command);
  const auto& speak = std::get<SpeakCommand>(*step.command);
  CHECK(speak.text == "<speak>\n.x");
  CHECK_FALSE(speak.oversized);
  reader.line("SPEAK");
  reader.line("0123456789");
  reader.line("0123456789");  // past 16 bytes
  CHECK(reader.in_block());
  step = reader.line(".");
  CHECK(std::get<SpeakCommand>(*step.command).oversized);
  CHECK_FALSE(reader.in_block());
  step = reader.line("LIST VOICES en-gb scotland");
  CHECK(std::get<ListVoicesCommand>(*step.command).language == "en-gb");
  CHECK(std::get<ListVoicesCommand>(*step.command).variant == "scotland");
  CHECK(event::index_mark("a\nb") == "700-a b\n700 INDEX MARK\n");
}

TEST_CASE("speech-dispatcher's settings become a Speak: rate, pitch, volume, voice, punctuation, spelling") {
  using namespace avspeech::speechd;
  ModuleOptions options;
  VoiceSettings settings(options);
  std::vector<avspeech::v1::Voice> voices(2);
  voices[0].set_name("English (America)");
  voices[0].add_languages("en-us");
  voices[1].set_name("German");
  voices[1].add_languages("de");
  SpeakCommand text{MessageKind::text, "<speak>Hi. <mark name=\"m\"/>You</speak>", false, 1};
  auto s = settings.speak(text, voices);
  CHECK(s.ssml());
  CHECK(s.rate() == 175);
  CHECK(s.pitch() == 50);
  CHECK(s.volume() == 100);
  CHECK(s.voice().empty());
  CHECK(s.punctuation() == avspeech::v1::PUNCTUATION_NONE);
  for (const auto& [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"rate", "-100"}, {"pitch", "100"}, {"volume", "-50"}, {"pitch_range", "-100"}, {"language", "de-AT"},
           {"punctuation_mode", "most"}, {"spelling_mode", "on"}})
    CHECK(settings.set(name, value));
  s = settings.speak(text, voices);
  CHECK(s.rate() == options.min_rate_wpm);
  CHECK(s.pitch() == 100);
  CHECK(s.volume() == 50);
  CHECK(s.pitch_range() == 0);
  CHECK(s.voice() == "de");  // de-AT: no such voice, so its language's
  CHECK(s.punctuation() == avspeech::v1::PUNCTUATION_SOME);
  CHECK(s.punctuation_characters() == options.punctuation_most);
  // Spelled letter by letter, its markup (the mark) kept.
  CHECK(s.text() == "<speak><say-as interpret-as=\"characters\">Hi. </say-as><mark name=\"m\"/>"
                    "<say-as interpret-as=\"characters\">You</say-as></speak>");
  CHECK(settings.set("synthesis_voice", "english (america)"));
  CHECK(settings.speak(text, voices).voice() == "English (America)");
  CHECK_FALSE(settings.set("rate", "101"));
  CHECK_FALSE(settings.set("volume", "loud"));
  CHECK(settings.set("some_future_parameter", "x"));  // ignored, not refused
  CHECK(message_ssml({MessageKind::key, "shift_a", false, 1}, false) ==
        "<speak>shift <say-as interpret-as=\"characters\">a</say-as> </speak>");
  CHECK(message_ssml({MessageKind::character, "<", false, 1}, false) ==
        "<speak><say-as interpret-as=\"characters\">&lt;</say-as></speak>");
}

TEST_CASE("the module answers speech-dispatcher's handshake, settings and voice list as the protocol says") {
  ServerProcess server;
  Module m(server.address());
  m.init();
  // speech-dispatcher first offers to play the audio itself: declined, avspeechd plays it.
  m.send("AUDIO\naudio_output_method=server\n.\n");
  CHECK(m.next_line() == "207 OK RECEIVING AUDIO SETTINGS");
  CHECK(m.next_line() == "303 ERROR INVALID PARAMETER OR VALUE");
  m.send("AUDIO\naudio_output_method=pulse\naudio_pulse_device=default\n.\n");
  CHECK(m.next_line() == "207 OK RECEIVING AUDIO SETTINGS");
  CHECK(m.next_line() == "203 OK AUDIO INITIALIZED");
  m.send("LOGLEVEL\nlog_level=3\n.\n");
  CHECK(m.next_line() == "207 OK RECEIVING LOGLEVEL SETTINGS");
  CHECK(m.next_line() == "203 OK LOGLEVEL SET");

  m.send("LIST VOICES\n");
  const auto voices = m.lines_until("200 OK VOICE LIST SENT");
  CHECK(voices.size() > 10);  // eSpeak NG's voices, one line each: name, language, variant
  bool american = false;
  for (const auto& v : voices)
    if (v == "200-English (America)\ten-us\tnone") american = true;
  CHECK(american);
  m.send("LIST VOICES de\n");
  for (const auto& v : m.lines_until("200 OK VOICE LIST SENT"))
    if (v.rfind("200-", 0) == 0) CHECK(v.find("\tde") != std::string::npos);
  m.send("LIST VOICES xx-nowhere\n");
  CHECK(m.next_line() == "304 CANT LIST VOICES");

  // Settings speech-dispatcher sends before every message, as it sends them.
  m.send("SET\npitch=0\npitch_range=0\nrate=20\nvolume=0\npunctuation_mode=some\nspelling_mode=off\n"
         "cap_let_recogn=none\nvoice=male1\nlanguage=en-US\nsynthesis_voice=NULL\n.\n");
  CHECK(m.next_line() == "203 OK RECEIVING SETTINGS");
  CHECK(m.next_line() == "203 OK SETTINGS RECEIVED");
  // Out of range, not a value of its kind, and a line that is no name=value.
  m.send("SET\nrate=250\n.\n");
  CHECK(m.next_line() == "203 OK RECEIVING SETTINGS");
  CHECK(m.next_line() == "303 ERROR INVALID PARAMETER OR VALUE");
  m.send("SET\npunctuation_mode=loud\n.\n");
  m.lines_until("203 OK RECEIVING SETTINGS");
  CHECK(m.next_line() == "303 ERROR INVALID PARAMETER OR VALUE");
  m.send("SET\nrate\n.\n");
  m.lines_until("203 OK RECEIVING SETTINGS");
  CHECK(m.next_line() == "302 ERROR BAD SYNTAX");
  m.send("DEBUG ON /tmp/sd-avspeech-debug\n");
  CHECK(m.next_line() == "200 OK DEBUGGING ON");
  m.send("HELLO THERE\n");
  CHECK(m.next_line() == "300 ERR UNKNOWN COMMAND");
  CHECK(m.quit() == 0);
}

TEST_CASE("a message is spoken with BEGIN, its index marks in order and END, each as avspeechd hears it") {
  ServerProcess server;
  // A display sees the timeline of what the module speaks.
  avspeech::ServerConnection::Options display_options;
  display_options.role = avspeech::v1::ROLE_DISPLAY;
  display_options.name = "display";
  avspeech::ServerConnection display(server.address(), display_options);
  Module m(server.address());
  m.init();
  // As speech-dispatcher sends it: SSML with its resume marks after every sentence, over
  // more than one line (the reader's own test has the escaped dots).
  const auto events = speak(m, "<speak>Hello there.<mark name=\"__spd_0\"/> How are you?<mark name=\"__spd_1\"/>\n"
                               "and fine.<mark name=\"__spd_2\"/></speak>");
  CHECK(Module::joined(events) ==
        "701 BEGIN | 700-__spd_0 | 700 INDEX MARK | 700-__spd_1 | 700 INDEX MARK | 700-__spd_2 | 700 INDEX MARK | 702 END");
  std::string words;
  while (auto message = display.receive(500ms)) {
    if (!message->has_timeline()) continue;
    for (const auto& w : message->timeline().words()) words += (words.empty() ? "" : " ") + w.text();
  }
  CHECK(words == "Hello there How are you and fine");

  // A character and a key are spoken too.
  m.send(speak_block("a", "CHAR"));
  m.lines_until("702 END");
  m.send(speak_block("shift_kp-enter", "KEY"));
  m.lines_until("702 END");
  CHECK(m.quit() == 0);
}

TEST_CASE("STOP ends the message at once with STOP; PAUSE stops at the next resume mark with PAUSE") {
  ServerProcess server;
  Module m(server.address());
  start_long_message(m);
  const auto stop_sent = std::chrono::steady_clock::now();
  m.send("STOP\n");
  CHECK(m.next_line(2s) == "703 STOP");
  const auto stop_took = std::chrono::steady_clock::now() - stop_sent;
  std::printf("speechd module: STOP to 703 STOP in %.1f ms\n", std::chrono::duration<double, std::milli>(stop_took).count());

  // A message after a stop is normal.
  CHECK(Module::joined(speak(m, "<speak>Again.</speak>")) == "701 BEGIN | 702 END");

  m.send(speak_block("<speak>First sentence here.<mark name=\"__spd_0\"/> Second one.<mark name=\"__spd_1\"/> "
                     "Third.</speak>"));
  m.lines_until("701 BEGIN");
  m.send("PAUSE\n");
  // It goes on to the first resume mark, reports it, and stops there: speech-dispatcher
  // resumes the message from that mark.
  CHECK(Module::joined(m.lines_until("704 PAUSE")) == "700-__spd_0 | 700 INDEX MARK | 704 PAUSE");
  CHECK(m.quit() == 0);
}

TEST_CASE("STOP stops the module's own message only: another client's speech queued behind it is heard") {
  ServerProcess server;
  Module m(server.address());
  start_long_message(m);
  // A script on the same avspeechd asks for speech that waits behind the module's message.
  avspeech::ServerConnection script(server.address(), {});
  avspeech::v1::Request subscribe;
  subscribe.mutable_subscribe();
  script.await_answer(script.send(subscribe), 5s);
  avspeech::v1::Request speak;
  speak.mutable_speak()->set_text("The script's announcement.");
  const auto accepted = script.await_answer(script.send(speak), 5s);
  REQUIRE(accepted.has_result());
  const auto announcement = accepted.result().speak().utterance();
  m.send("STOP\n");
  CHECK(m.next_line(2s) == "703 STOP");
  std::optional<avspeech::v1::UtteranceEvent::Kind> end;
  while (!end) {
    const auto e = script.receive(10s);
    REQUIRE(e);
    if (!e->has_utterance_event() || e->utterance_event().utterance() != announcement) continue;
    const auto kind = e->utterance_event().kind();
    if (kind != avspeech::v1::UtteranceEvent::STARTED && kind != avspeech::v1::UtteranceEvent::WORD) end = kind;
  }
  CHECK(*end == avspeech::v1::UtteranceEvent::FINISHED);
  CHECK(m.quit() == 0);
}

TEST_CASE("bad messages are refused with CANT SPEAK and the module goes on") {
  ServerProcess server;
  Module m(server.address(), {"--max-message-kb", "1"});
  m.init();
  const auto refused = [&](const std::string& block) {
    m.send(block);
    CHECK(m.next_line() == "202 OK RECEIVING MESSAGE");
    CHECK(m.next_line() == "301 ERROR CANT SPEAK");
  };
  refused(speak_block("<speak>" + std::string(2000, 'a') + "</speak>"));  // over the module's limit
  refused(speak_block(""));                                               // nothing to say
  refused(speak_block("<speak>bad \xff\xfe bytes</speak>"));              // avspeechd refuses it
  m.send("SET\nlanguage=xx-nowhere\nsynthesis_voice=No Such Voice\n.\n");  // unknown: avspeechd's default voice
  m.lines_until("203 OK SETTINGS RECEIVED");
  CHECK(Module::joined(speak(m, "<speak>Still here.</speak>")) == "701 BEGIN | 702 END");
  CHECK(m.quit() == 0);
}

TEST_CASE("avspeechd going away stops the message; the module reconnects and a message waits for it") {
  const int port = avspeech::test::free_port();
  const std::string address = "127.0.0.1:" + std::to_string(port);
  auto server = std::make_unique<ServerProcess>(std::vector<std::string>{"--listen", address});
  Module m(address);
  m.init();
  m.send(speak_block("<speak>This sentence is long enough to be playing when the server goes away for a while.</speak>"));
  m.lines_until("701 BEGIN");
  server.reset();  // SIGTERM: what it played is gone
  CHECK(m.next_line(5s) == "703 STOP");

  // With no server, a message waits up to the answer timeout, then cannot be spoken.
  m.send(speak_block("<speak>Nobody listens.</speak>"));
  CHECK(m.next_line() == "202 OK RECEIVING MESSAGE");
  CHECK(m.next_line(6s) == "301 ERROR CANT SPEAK");

  // A server that comes back within the timeout gets the waiting message, at once: by now
  // the link's backoff has grown to seconds, but a waiting message has it try every 200 ms.
  m.send(speak_block("<speak>Back again.</speak>"));
  CHECK(m.next_line() == "202 OK RECEIVING MESSAGE");
  server = std::make_unique<ServerProcess>(std::vector<std::string>{"--listen", address});
  const auto back = std::chrono::steady_clock::now();
  CHECK(m.next_line(6s) == "200 OK SPEAKING");
  CHECK(avspeech::test::below("speechd module: a waiting message spoken after avspeechd is back",
                              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - back).count(),
                              1000, "ms"));
  CHECK(Module::joined(m.lines_until("702 END")) == "701 BEGIN | 702 END");
  CHECK(m.quit() == 0);
}

TEST_CASE("without avspeechd the module still loads, and it exits when speech-dispatcher closes its input") {
  Module m("127.0.0.1:" + std::to_string(avspeech::test::free_port()));
  m.send("INIT\n");
  const auto lines = m.lines_until("299 OK LOADED SUCCESSFULLY", 6s);
  CHECK(lines.front().find("not there yet") != std::string::npos);
  m.process().close_input();
  CHECK(m.process().wait(5s) == 0);
}
