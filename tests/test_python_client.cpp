// The Python client against a real avspeechd on loopback, with the virtual audio sink: its
// command line (client/python/avspeech_cli.py) must receive the timeline, have the display
// engine estimate the server's clock (here the same clock, so the offset is ~0) and print
// each phoneme, in order, once the engine's view of the audio clock has reached it; its
// library (avspeech_client.py, avspeech_display.py) must serve a program of its own without
// the command line.
// ctest-labels: python
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/support/bounds.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/test_support.hpp"

extern char** environ;

using avspeech::test::lines_with;

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

constexpr const char* kPython = "/usr/bin/python3";

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// This process's environment for a Python that loads the engine's library: in a sanitized
// build, with the sanitizers' runtimes preloaded (/usr/bin/python3 is not linked with them)
// and leak checking off for the interpreter, which keeps its objects to the end by design.
std::vector<std::string> python_environment() {
  std::vector<std::string> env;
  const std::string preload = AVSPEECH_PYTHON_PRELOAD;
  std::string asan_options;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    if (entry.rfind("ASAN_OPTIONS=", 0) == 0) asan_options = entry.substr(13);
    else if (preload.empty() || entry.rfind("LD_PRELOAD=", 0) != 0) env.push_back(entry);
  }
  if (!preload.empty()) {
    env.push_back("LD_PRELOAD=" + preload);
    asan_options += (asan_options.empty() ? "" : ":") + std::string("detect_leaks=0");
  }
  if (!asan_options.empty()) env.push_back("ASAN_OPTIONS=" + asan_options);
  return env;
}

// Starts `args` with stdin from /dev/null and stdout, stderr into files, in python_environment().
pid_t spawn(const std::vector<std::string>& args, const fs::path& out, const fs::path& err) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  std::vector<std::string> copy = args, env = python_environment();
  std::vector<char*> argv, envp;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  pid_t pid = -1;
  const int e = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (e != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(e));
  return pid;
}

// Waits for `pid` up to `timeout`; kills it if it is still running then. The exit status,
// or -1 if it did not exit normally (killed, or by a signal).
int wait_for(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (r < 0) return -1;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(10ms);
  }
}

// avspeechd on an ephemeral loopback port with the virtual sink. The destructor stops it
// (SIGTERM, then SIGKILL if it does not exit within 5 s) even when a check failed.
struct Run {
  int status = -1;
  std::string out, err;
};

// Runs the Python client with `args` after the common ones.
Run run_client(const fs::path& dir, int port, const std::vector<std::string>& args) {
  std::vector<std::string> argv = {kPython,
                                   std::string(AVSPEECH_PYTHON_DIR) + "/avspeech_cli.py",
                                   "--generated",
                                   AVSPEECH_PYTHON_GENERATED,
                                   "--engine",
                                   AVSPEECH_ENGINE_LIBRARY,
                                   "--server",
                                   "127.0.0.1:" + std::to_string(port)};
  argv.insert(argv.end(), args.begin(), args.end());
  const fs::path out = dir / "client.out", err = dir / "client.err";
  Run r;
  r.status = wait_for(spawn(argv, out, err), 60s);
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

// The python the client must run on has protobuf (a declared dependency: not a skip).
void require_python_protobuf(const fs::path& dir) {
  const fs::path out = dir / "python.out", err = dir / "python.err";
  const int status = wait_for(spawn({kPython, "-c", "import google.protobuf"}, out, err), 30s);
  INFO("stderr: " << read_file(err));
  if (status != 0)
    FAIL(std::string(kPython) + " cannot import google.protobuf: install Debian's python3-protobuf "
                                "(a build dependency of avspeech)");
}

std::optional<double> number_or(const std::string& line, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex("\"" + key + "\":(-?[0-9.eE+-]+)"))) return std::nullopt;
  return std::stod(m[1]);
}

double number(const std::string& line, const std::string& key) {
  const auto n = number_or(line, key);
  INFO("line: " << line);
  REQUIRE(n);
  return *n;
}

std::string text(const std::string& line, const std::string& key) {
  std::smatch m;
  INFO("line: " << line);
  REQUIRE(std::regex_search(line, m, std::regex("\"" + key + "\":\"((?:[^\"\\\\]|\\\\.)*)\"")));
  return m[1];
}

}  // namespace

TEST_CASE("the Python client speaks through avspeechd and prints each phoneme when it is heard") {
  avspeech::test::TempDir dir("avspeech-python-client");
  require_python_protobuf(dir.path());
  avspeech::test::ServerProcess server;

  const Run r = run_client(dir.path(), server.port(), {"speak", "First, a few practice questions."});
  INFO("client stdout:\n" << r.out << "\nclient stderr:\n" << r.err << "\nserver log:\n" << server.log());
  REQUIRE(r.status == 0);

  // The timeline arrived, in chunks that follow each other, the last one final.
  const auto chunks = lines_with(r.out, "\"event\":\"timeline\"");
  REQUIRE(!chunks.empty());
  double covered = 0, chunk_phonemes = 0;
  for (const auto& line : chunks) {
    CHECK(number(line, "begin") == covered);
    covered = number(line, "end");
    chunk_phonemes += number(line, "phonemes");
  }
  CHECK(chunks.back().find("\"final\":true") != std::string::npos);

  // Calibration clicks: accepted, played through the speech queue, finished.
  const Run c = run_client(dir.path(), server.port(), {"calibrate", "--clicks", "2", "--interval-ms", "300"});
  INFO("calibrate stdout:\n" << c.out << "\ncalibrate stderr:\n" << c.err);
  CHECK(c.status == 0);
  CHECK(lines_with(c.out, "\"event\":\"finished\"").size() == 1);

  // Every phoneme printed once, in order, and the first sound is the "f" of "First".
  const auto phonemes = lines_with(r.out, "\"event\":\"phoneme\"");
  REQUIRE(phonemes.size() >= 20);
  CHECK(static_cast<double>(phonemes.size()) == chunk_phonemes);
  std::vector<std::string> spoken;
  for (const auto& line : phonemes)
    if (const std::string ipa = text(line, "ipa"); !ipa.empty()) spoken.push_back(ipa);
  REQUIRE(!spoken.empty());
  CHECK(spoken.front() == "f");

  double previous_start = -1, previous_index = -1, max_late = 0, sum_late = 0, max_offset = 0, max_rtt = 0,
         max_beyond_bound = -1e9;
  std::vector<double> lateness;
  for (const auto& line : phonemes) {
    INFO("line: " << line);
    CHECK(number(line, "index") == previous_index + 1);
    CHECK(number(line, "start") > previous_start);
    // Printed only once the client's own clock says the phoneme is being heard.
    CHECK(number(line, "position") >= number(line, "start"));
    CHECK(number(line, "position_ms") >= number(line, "start_ms"));
    // Client and server read the same CLOCK_MONOTONIC: the estimate must find ~0.
    CHECK(number(line, "rtt_ms") >= 0);
    previous_index = number(line, "index");
    previous_start = number(line, "start");
    const double late = number(line, "late_ms");
    lateness.push_back(late);
    max_late = std::max(max_late, late);
    sum_late += late;
    max_offset = std::max(max_offset, std::abs(number(line, "offset_ms")));
    // The true offset is 0, so the estimate must lie within the bound it claims (printed to 1 us).
    max_beyond_bound = std::max(max_beyond_bound, std::abs(number(line, "offset_ms")) - number(line, "error_bound_ms"));
    max_rtt = std::max(max_rtt, number(line, "rtt_ms"));
  }
  std::sort(lateness.begin(), lateness.end());
  const double median_late = lateness[lateness.size() / 2];
  // Early phonemes may still carry a first exchange's round trip (3.3 ms under a sanitizer), so
  // the worst one is held to the estimator's own bound, and the settled estimate to 1 ms.
  CHECK(avspeech::test::below("Python client: worst phoneme's |clock offset| beyond its error bound", max_beyond_bound, 0.002, "ms"));
  // Printed at the moment, not in a burst at the end (loose: the VM may be busy).
  CHECK(avspeech::test::below("Python client: median lateness of a printed phoneme", median_late, 20.0, "ms"));

  const auto connected = lines_with(r.out, "\"event\":\"connected\"");
  REQUIRE(connected.size() == 1);
  CHECK(avspeech::test::below("Python client: |clock offset| beyond its error bound when connected",
                              std::abs(number(connected[0], "offset_ms")) - number(connected[0], "error_bound_ms"), 0.002, "ms"));
  CHECK(number(connected[0], "error_bound_ms") >= 0);  // the engine's clock was ready before the speech
  CHECK(lines_with(r.out, "\"reason\":\"ANCHOR_STARTED\"").size() == 1);
  CHECK(lines_with(r.out, "\"reason\":\"ANCHOR_ENDED\"").size() == 1);
  const auto finished = lines_with(r.out, "\"event\":\"finished\"");
  REQUIRE(finished.size() == 1);
  CHECK(avspeech::test::below("Python client: |clock offset| at the end", std::abs(number(finished[0], "offset_ms")), 1.0, "ms"));

  std::cout << "python client: " << phonemes.size() << " phonemes in " << chunks.size() << " timeline chunk(s); "
            << "clock offset " << number(finished[0], "offset_ms") << " ms (max |offset| " << max_offset
            << " ms), round trip " << number(finished[0], "rtt_ms") << " ms (max " << max_rtt << " ms), error bound "
            << number(finished[0], "error_bound_ms") << " ms; lateness of the printed phonemes: median "
            << median_late << " ms, mean " << sum_late / static_cast<double>(phonemes.size()) << " ms, max "
            << max_late << " ms\n";
}

TEST_CASE("the Python library alone: a display connection run by the engine, its clock, the timeline of a spoken text") {
  avspeech::test::TempDir dir("avspeech-python-library");
  require_python_protobuf(dir.path());
  avspeech::test::ServerProcess server;
  // A program of its own, as README.md's "As a library" shows: nothing of avspeech_cli.py.
  const fs::path program = dir.path() / "use_library.py";
  std::ofstream(program) << R"(import sys, time
sys.path.insert(0, sys.argv[1])
import avspeech_client as av
from avspeech_display import Display
from avspeech_engine import Engine
assert not hasattr(av, "main") and "avspeech_cli" not in sys.modules
av.load_protocol(sys.argv[2])
port = int(sys.argv[3])
display = Display("127.0.0.1", port, engine=Engine({"name": "library test"}, sys.argv[4]))
display.wait_welcome()
deadline = time.monotonic() + 5
while not display.view()["clock"]["ready"] and time.monotonic() < deadline:
    display.pump(0.05)
control = av.Connection("127.0.0.1", port, name="control")
control.hello(av.pb.ROLE_CONTROL, "library test")
utterance = control.ask(av.pb.Request(speak=av.pb.Speak(text="Hello."))).speak.utterance
timeline = None
deadline = time.monotonic() + 10
while time.monotonic() < deadline and not (timeline and timeline["finished"]):
    display.pump(0.2)
    timeline = display.engine.timeline(utterance)
clock = display.view()["clock"]
print("ready %s offset_ns %d phonemes %d final %s" % (clock["ready"], clock["offset_ns"], len(timeline["phonemes"]),
                                                       timeline["finished"]))
)";
  const fs::path out = dir.path() / "library.out", err = dir.path() / "library.err";
  const int status = wait_for(spawn({kPython, program.string(), AVSPEECH_PYTHON_DIR, AVSPEECH_PYTHON_GENERATED,
                                     std::to_string(server.port()), AVSPEECH_ENGINE_LIBRARY},
                                    out, err),
                              30s);
  const std::string printed = read_file(out);
  INFO("stdout: " << printed << "\nstderr: " << read_file(err));
  REQUIRE(status == 0);
  std::smatch m;
  REQUIRE(std::regex_search(printed, m, std::regex(R"(ready (\w+) offset_ns (-?\d+) phonemes (\d+) final True)")));
  CHECK(m[1] == "True");
  CHECK(avspeech::test::below("Python display engine: |clock offset|, the same machine's clock", std::abs(std::stod(m[2])) / 1e6, 5.0, "ms"));
  CHECK(std::stoi(m[3]) >= 3);                      // h, @, l, oU and the pause
}

TEST_CASE("the Python library speaks, subscribes and iterates over the events as they are heard") {
  avspeech::test::TempDir dir("avspeech-python-speak");
  require_python_protobuf(dir.path());
  avspeech::test::ServerProcess server;
  // Two control connections: one speaks, the other subscribes with words and sees both of
  // its utterances; speak(wait=True) returns the FINISHED event once heard.
  const fs::path program = dir.path() / "speak.py";
  std::ofstream(program) << R"(import sys
sys.path.insert(0, sys.argv[1])
import avspeech_client as av
av.load_protocol(sys.argv[2])
port = int(sys.argv[3])
speaker = av.Connection("127.0.0.1", port, name="speaker")
speaker.hello(av.pb.ROLE_CONTROL, "speaker")
listener = av.Connection("127.0.0.1", port, name="listener")
listener.hello(av.pb.ROLE_CONTROL, "listener")
listener.subscribe(words=True)
first = speaker.speak("Hello there.")
finished = speaker.speak("Good morning, everyone.", wait=True)
print("first %d queue %d finished %s of %d" % (first.utterance, first.queue_position,
                                              av.pb.UtteranceEvent.Kind.Name(finished.kind), finished.utterance))
seen = []
for event in listener.events(timeout=3):
    seen.append("%d:%s:%s" % (event.utterance, av.pb.UtteranceEvent.Kind.Name(event.kind), event.word))
print("listener " + " ".join(seen))
try:
    speaker.speak("This one is cut short, long before it could ever end on its own.", rate=80)
    late = speaker.speak("Stop.", interrupt=True, wait=True)
    print("interrupted then %s" % av.pb.UtteranceEvent.Kind.Name(late.kind))
except av.UtteranceEnded as e:
    print("ended %s" % av.pb.UtteranceEvent.Kind.Name(e.event.kind))
try:
    speaker.speak("hello", voice="xx-nowhere")
except av.ServerError as e:
    print("refused %s" % e)
# events(timeout=0) reads the socket once: the STARTED that arrived meanwhile is there.
polled = listener.speak("Polled.")
import time
time.sleep(1.0)
kinds = [av.pb.UtteranceEvent.Kind.Name(e.kind) for e in listener.events(timeout=0, utterance=polled.utterance)]
print("polled " + " ".join(kinds))
try:
    speaker.speak("A sentence that takes far longer than a tenth of a second.", wait=True, wait_timeout=0.1)
except av.ProtocolError as e:
    print("gave up: %s" % e)
)";
  const fs::path out = dir.path() / "speak.out", err = dir.path() / "speak.err";
  const int status = wait_for(spawn({kPython, program.string(), AVSPEECH_PYTHON_DIR, AVSPEECH_PYTHON_GENERATED,
                                     std::to_string(server.port())},
                                    out, err),
                              60s);
  const std::string printed = read_file(out);
  INFO("stdout: " << printed << "\nstderr: " << read_file(err) << "\nserver log:\n" << server.log());
  REQUIRE(status == 0);
  std::smatch m;
  REQUIRE(std::regex_search(printed, m, std::regex(R"(first (\d+) queue 0 finished FINISHED of (\d+))")));
  const std::string first = m[1], second = m[2];
  CHECK(first != second);
  // The listener heard each utterance start, say its words in order, and finish. (The end of
  // one and the start of the next are heard at the same instant: their order may go either way.)
  std::string heard = printed.substr(printed.find("listener ") + 9);
  heard = heard.substr(0, heard.find('\n'));
  std::map<std::string, std::string> per_utterance;
  std::istringstream tokens(heard);
  for (std::string token; tokens >> token;) {
    const auto colon = token.find(':');
    per_utterance[token.substr(0, colon)] += token.substr(colon + 1) + " ";
  }
  CHECK(per_utterance.size() == 2);
  for (const auto& [utterance, text] : {std::pair{first, "Hello there."}, std::pair{second, "Good morning, everyone."}}) {
    std::string expected = "STARTED: ";
    for (const std::string& word : avspeech::test::words_rendered(AVSPEECH_CLI, text)) expected += "WORD:" + word + " ";
    expected += "FINISHED: ";
    INFO("utterance " << utterance);
    CHECK(per_utterance[utterance] == expected);
  }
  // The interrupting utterance is spoken and heard; the one it cut is not waited for.
  CHECK(printed.find("interrupted then FINISHED") != std::string::npos);
  CHECK(printed.find("refused") != std::string::npos);
  CHECK(printed.find("unknown voice") != std::string::npos);
  CHECK(printed.find("polled STARTED") != std::string::npos);
  CHECK(printed.find("did not end within 0.1 s") != std::string::npos);
}

TEST_CASE("the Python client reports the server's errors and exits non-zero") {
  avspeech::test::TempDir dir("avspeech-python-client-errors");
  require_python_protobuf(dir.path());
  avspeech::test::ServerProcess server({"--token", "sesame"});

  SECTION("a control connection without the token is refused") {
    const Run r = run_client(dir.path(), server.port(), {"speak", "hello"});
    INFO("client stdout:\n" << r.out << "\nclient stderr:\n" << r.err);
    CHECK(r.status == 1);
    CHECK(r.out.find("\"code\":\"ERROR_UNAUTHORIZED\"") != std::string::npos);
    CHECK(r.err.find("needs an access token") != std::string::npos);
  }
  SECTION("an unknown voice is refused with the server's message") {
    const Run r = run_client(dir.path(), server.port(), {"--token", "sesame", "speak", "hello", "--voice", "xx-nowhere"});
    INFO("client stdout:\n" << r.out << "\nclient stderr:\n" << r.err);
    CHECK(r.status == 1);
    CHECK(r.out.find("\"code\":\"ERROR_INVALID_ARGUMENT\"") != std::string::npos);
    CHECK(r.out.find("unknown voice") != std::string::npos);
  }
  SECTION("no server: a clear message and status 3") {
    // Nothing listens on port 1 (it would take root to).
    const Run r = run_client(dir.path(), 1, {"--timeout", "2", "speak", "hello"});
    INFO("client stdout:\n" << r.out << "\nclient stderr:\n" << r.err);
    CHECK(r.status == 3);
    CHECK(r.err.find("cannot connect") != std::string::npos);
  }
}
