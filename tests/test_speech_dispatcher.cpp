// The real speech-dispatcher (Debian's, started here with a configuration of its own)
// speaking through sd_avspeech to a real avspeechd: spd-say and a python3-speechd client,
// as the desktop's applications reach it. A display connection sees what avspeechd plays.
// Checks: the display gets the timeline of what spd-say says; BEGIN, index marks in order
// and END reach the client, BEGIN no earlier than the first sample is heard; a stop silences
// the audio within the time of one audio buffer; a killed module (reloaded by
// speech-dispatcher) and a restarted avspeechd are survived.
// ctest-labels: speechd
#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "client/net/server_connection.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/piped_process.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace v1 = avspeech::v1;
using avspeech::test::PipedProcess;
using avspeech::test::ServerProcess;

namespace {

constexpr const char* kPython = "/usr/bin/python3";  // Debian's, with python3-speechd
constexpr int kVirtualLatencyMs = 50;                 // the test server's audio buffer

std::string scratch_dir() {
  const fs::path dir = fs::temp_directory_path() / ("avspeech-speechd-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "log");
  return dir.string();
}

// A speech-dispatcher of its own: its socket, configuration and logs in `dir`, sd_avspeech
// its only module, talking to avspeechd at `server`.
class SpeechDispatcher {
 public:
  SpeechDispatcher(const std::string& dir, const std::string& server) : dir_(dir) {
    std::ofstream(dir + "/speechd.conf") << "AddModule \"avspeech\" \"" << AVSPEECH_SPEECHD_MODULE << "\" \"" << dir
                                         << "/avspeech.conf\"\nDefaultModule avspeech\nLogLevel 4\n";
    std::ofstream(dir + "/avspeech.conf") << "# sd_avspeech's configuration\nserver = " << server
                                          << "\nanswer-timeout-ms = 5000\n";
    process_ = std::make_unique<PipedProcess>(std::vector<std::string>{
        "/usr/bin/speech-dispatcher", "--run-single", "--timeout", "0", "--communication-method", "unix_socket",
        "--socket-path", socket(), "--config-dir", dir, "--log-dir", dir + "/log", "--pid-file", dir + "/pid"});
    REQUIRE(avspeech::test::wait_until([&] { return fs::exists(socket()); }, 10s));
  }
  std::string socket() const { return dir_ + "/sock"; }
  std::string environment() const { return "SPEECHD_ADDRESS=unix_socket:" + socket(); }
  std::string module_log() const {
    std::ifstream in(dir_ + "/log/avspeech.log");
    return {std::istreambuf_iterator<char>(in), {}};
  }
  pid_t pid() const {
    std::ifstream in(dir_ + "/pid");
    pid_t pid = 0;
    in >> pid;
    return pid;
  }

 private:
  std::string dir_;
  std::unique_ptr<PipedProcess> process_;
};

// What a display of the server sees: the words of the timelines and the anchors.
struct DisplayView {
  std::vector<std::string> words;
  std::vector<v1::AudioAnchor> anchors;

  void take(avspeech::ServerConnection& display, std::chrono::milliseconds quiet) {
    while (auto m = display.receive(quiet)) {
      if (m->has_timeline())
        for (const auto& w : m->timeline().words()) words.push_back(w.text());
      if (m->has_anchor()) anchors.push_back(m->anchor());
    }
  }
  std::string text() const {
    std::string s;
    for (const auto& w : words) s += (s.empty() ? "" : " ") + w;
    return s;
  }
  const v1::AudioAnchor* last(v1::AnchorReason reason) const {
    for (auto it = anchors.rbegin(); it != anchors.rend(); ++it)
      if (it->reason() == reason) return &*it;
    return nullptr;
  }
};

std::unique_ptr<avspeech::ServerConnection> display_of(const ServerProcess& server) {
  avspeech::ServerConnection::Options o;
  o.role = v1::ROLE_DISPLAY;
  o.name = "display";
  return std::make_unique<avspeech::ServerConnection>(server.address(), o);
}

avspeech::test::CommandResult spd_say(const SpeechDispatcher& sd, const std::string& text) {
  return avspeech::test::run_command(sd.environment() + " timeout 30 spd-say -w -o avspeech '" + text + "' 2>&1");
}

// The client's JSON lines: (event, time, mark).
struct ClientEvent {
  std::string event, mark;
  std::int64_t t_ns = 0;
};
std::vector<ClientEvent> run_client(const SpeechDispatcher& sd, const std::vector<std::string>& args) {
  std::string command = sd.environment() + " timeout 60 " + kPython + " " + AVSPEECH_TEST_SCRIPTS_DIR + "/speechd_client.py";
  for (const auto& a : args) command += " '" + a + "'";
  const auto r = avspeech::test::run_command(command + " 2>&1");
  INFO("client output:\n" << r.out);
  CHECK(r.status == 0);
  std::vector<ClientEvent> events;
  const std::regex line(R"re(\{"event": "([a-z_]+)", "t_ns": (\d+)(?:, "mark": "([^"]*)")?\})re");
  for (std::sregex_iterator it(r.out.begin(), r.out.end(), line), end; it != end; ++it)
    events.push_back({(*it)[1].str(), (*it)[3].str(), std::stoll((*it)[2].str())});
  return events;
}

void require_speech_dispatcher() {
  if (!fs::exists("/usr/bin/speech-dispatcher") || !fs::exists("/usr/bin/spd-say"))
    avspeech::test::skip_test("speech-dispatcher is not installed (deploy/install-deps.sh installs it)");
  if (avspeech::test::run_command(std::string(kPython) + " -c 'import speechd' 2>&1").status != 0)
    avspeech::test::skip_test("python3-speechd is not installed");
}

}  // namespace

TEST_CASE("speech-dispatcher speaks through sd_avspeech: spd-say, index marks, stop, restarts") {
  require_speech_dispatcher();
  const int port = avspeech::test::free_port();
  const std::string address = "127.0.0.1:" + std::to_string(port);
  const std::vector<std::string> server_args{"--listen", address, "--virtual-latency-ms",
                                             std::to_string(kVirtualLatencyMs)};
  auto server = std::make_unique<ServerProcess>(server_args);
  auto display = display_of(*server);
  const std::string dir = scratch_dir();
  SpeechDispatcher sd(dir, address);
  INFO("module log:\n" << sd.module_log());

  // spd-say: the face gets the timeline of what it says.
  DisplayView view;
  auto said = spd_say(sd, "Hello from the desktop");
  CHECK(said.status == 0);
  view.take(*display, 300ms);
  CHECK(view.text() == "Hello from the desktop");

  // Index marks in order; BEGIN once the first sample is heard, not before.
  const auto marks = run_client(sd, {"marks", "<speak>One two.<mark name=\"first\"/> Three four?<mark name=\"second\"/> "
                                              "Five six.<mark name=\"third\"/></speak>"});
  std::vector<std::string> kinds;
  for (const auto& e : marks) kinds.push_back(e.event + (e.mark.empty() ? "" : " " + e.mark));
  CHECK(kinds == std::vector<std::string>{"speak_called", "begin", "index_marks first", "index_marks second",
                                          "index_marks third", "end"});
  view = {};
  view.take(*display, 300ms);
  const v1::AudioAnchor* started = view.last(v1::ANCHOR_STARTED);
  REQUIRE(started);
  REQUIRE(kinds.size() == 6);
  const double begin_after_dac_ms = static_cast<double>(marks[1].t_ns - started->server_time_ns()) / 1e6;
  std::printf("speech-dispatcher: speak() to BEGIN %.1f ms; BEGIN %.2f ms after the first sample was heard\n",
              static_cast<double>(marks[1].t_ns - marks[0].t_ns) / 1e6, begin_after_dac_ms);
  CHECK(begin_after_dac_ms >= 0);
  CHECK(avspeech::test::below("speech-dispatcher: BEGIN after the first sample is heard", begin_after_dac_ms, 100, "ms"));

  // Stop: the audio stops within one audio buffer of the client's stop (what the buffer holds
  // is heard; the path through speech-dispatcher and the module is allowed 25 ms).
  const auto stop = run_client(sd, {"stop", "This sentence goes on for a good while, long enough to be stopped "
                                            "well before its end by the client.", "0.4"});
  REQUIRE(stop.size() == 3);
  CHECK(stop[1].event == "stop_called");
  CHECK(stop[2].event == "cancel");
  view = {};
  view.take(*display, 300ms);
  const v1::AudioAnchor* stopped = view.last(v1::ANCHOR_STOPPED);
  REQUIRE(stopped);
  const double silent_after_ms = static_cast<double>(stopped->server_time_ns() - stop[1].t_ns) / 1e6;
  std::printf("speech-dispatcher: stop() to silence at the DAC %.1f ms (audio buffer %d ms), to CANCEL %.1f ms\n",
              silent_after_ms, kVirtualLatencyMs, static_cast<double>(stop[2].t_ns - stop[1].t_ns) / 1e6);
  CHECK(avspeech::test::below("speech-dispatcher: stop() to silence at the DAC", silent_after_ms,
                              kVirtualLatencyMs + 25, "ms"));

  // The module killed. speech-dispatcher notices when it next writes to it (that message is
  // lost) and reloads dead modules on SIGUSR1, as its manual says; then speech goes on.
  const auto pid = avspeech::test::run_command("pgrep -f '^" + std::string(AVSPEECH_SPEECHD_MODULE) + " " + dir + "'");
  REQUIRE(pid.status == 0);
  REQUIRE(avspeech::test::run_command("kill -9 " + pid.out).status == 0);
  std::this_thread::sleep_for(300ms);
  avspeech::test::run_command(sd.environment() + " timeout 5 spd-say -o avspeech 'Nobody hears this' 2>&1");
  std::this_thread::sleep_for(500ms);
  REQUIRE(::kill(sd.pid(), SIGUSR1) == 0);
  REQUIRE(avspeech::test::wait_until(
      [&] { return avspeech::test::run_command("pgrep -f '^" + std::string(AVSPEECH_SPEECHD_MODULE) + " " + dir + "'").status == 0; },
      5s));
  said = spd_say(sd, "The module is back");
  CHECK(said.status == 0);
  view = {};
  view.take(*display, 300ms);
  CHECK(view.text() == "The module is back");

  // avspeechd restarted: the module reconnects by itself.
  display.reset();
  server.reset();
  server = std::make_unique<ServerProcess>(server_args);
  display = display_of(*server);
  said = spd_say(sd, "And so is the server");
  CHECK(said.status == 0);
  view = {};
  view.take(*display, 300ms);
  CHECK(view.text() == "And so is the server");
  fs::remove_all(dir);
}
