// avspeech-display against a real server, headless: its frame log must follow the server's
// timeline (checked against a timeline received independently) and its audio positions
// must match the server's anchors at the instants the frames are meant to be seen.
// ctest-labels: display
#include <catch2/catch.hpp>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>
#include <vector>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include "client/net/server_connection.hpp"
#include "common/timeline_proto.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace std::chrono_literals;

namespace {
std::string field(const std::string& line, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex("\"" + key + "\":(\"[^\"]*\"|-?[0-9.]+)"))) return "";
  std::string v = m[1];
  if (!v.empty() && v.front() == '"') v = v.substr(1, v.size() - 2);
  return v;
}
}  // namespace

TEST_CASE("a headless display's frames follow the server's timeline and audio clock") {
  test::ServerProcess server;
  ServerConnection::Options watch;
  watch.role = v1::ROLE_DISPLAY;
  ServerConnection watcher(server.address(), watch);

  const std::string log_path = "/tmp/avspeech-display-test-" + std::to_string(getpid()) + ".jsonl";
  const std::string display = std::string(AVSPEECH_DISPLAY);
  const pid_t pid = fork();
  if (pid == 0) {
    execl(display.c_str(), display.c_str(), "--server", server.address().c_str(), "--headless", "--width", "320",
          "--height", "240", "--fps", "50", "--simulate-stalls", "--seed", "7", "--duration", "8", "--frame-log",
          log_path.c_str(), "--log-level", "warning", static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(1s);
  ServerConnection control(server.address(), {});
  v1::Request speak;
  speak.mutable_speak()->set_text("First, a few practice questions. Is this working? Yes, it is.");
  const auto answer = control.await_answer(control.send(speak), 5s);
  REQUIRE(answer.has_result());
  const auto utterance = answer.result().speak().utterance();

  UtteranceTimeline timeline(utterance, 22050);
  std::optional<v1::AudioAnchor> started;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  bool ended = false;
  while (!ended && std::chrono::steady_clock::now() < deadline) {
    auto m = watcher.receive(1s);
    if (!m) continue;
    if (m->has_timeline() && m->timeline().utterance() == utterance) timeline.append(from_proto(m->timeline()));
    if (m->has_anchor() && m->anchor().utterance() == utterance) {
      if (m->anchor().reason() == v1::ANCHOR_STARTED) started = m->anchor();
      if (m->anchor().reason() == v1::ANCHOR_ENDED) ended = true;
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  REQUIRE(started);
  REQUIRE(timeline.finished());

  std::ifstream in(log_path);
  int frames = 0, checked = 0, viseme_mismatches = 0;
  double worst_ms = 0;
  for (std::string line; std::getline(in, line);) {
    ++frames;
    if (field(line, "state") != "playing" || std::stoull(field(line, "utterance")) != utterance) continue;
    const auto position = std::stoll(field(line, "position"));
    const auto seen_ns = std::stoll(field(line, "server_ns"));
    if (viseme_name(timeline.viseme_at(position)) != field(line, "viseme")) ++viseme_mismatches;
    // The server's own anchor says which sample is heard at seen_ns.
    const double expected = static_cast<double>(started->position()) +
                            static_cast<double>(seen_ns - started->server_time_ns()) * 1e-9 *
                                static_cast<double>(started->rate_millihertz()) / 1000.0;
    worst_ms = std::max(worst_ms, std::abs(static_cast<double>(position) - expected) / 22.05);
    ++checked;
  }
  std::remove(log_path.c_str());
  std::printf("display: %d frames, %d while speaking, worst |position - anchor| %.3f ms, %d viseme mismatches\n", frames,
              checked, worst_ms, viseme_mismatches);
  CHECK(checked > 20);
  CHECK(viseme_mismatches == 0);
  CHECK(test::below("display: worst |position - anchor|", worst_ms, 1.0, "ms"));
}

TEST_CASE("a headless display draws at a screen's refresh unless told otherwise, and --fps 0 uncaps it") {
  test::ServerProcess server;
  const auto frames_drawn = [&](const std::vector<std::string>& extra) {
    const std::string log_path = "/tmp/avspeech-display-fps-" + std::to_string(getpid()) + ".jsonl";
    std::string command = std::string(AVSPEECH_DISPLAY) + " --server " + server.address() +
                          " --headless --width 64 --height 48 --duration 2 --log-level warning --frame-log " + log_path;
    for (const auto& e : extra) command += " " + e;
    const auto run = test::run_command(command + " 2>&1");
    INFO(command << "\n" << run.out);
    CHECK(run.status == 0);
    std::ifstream in(log_path);
    int frames = 0;
    for (std::string line; std::getline(in, line);) ++frames;
    std::remove(log_path.c_str());
    return frames;
  };
  const int by_default = frames_drawn({});
  const int uncapped = frames_drawn({"--fps", "0"});
  std::printf("headless frames in 2 s: %d by default, %d with --fps 0\n", by_default, uncapped);
  // 60 a second at most (a load can only make fewer), where it used to draw thousands.
  CHECK(by_default <= 2 * 60 + 2);
  CHECK(by_default > 10);
  CHECK(uncapped > 2 * 60 + 2);
}
