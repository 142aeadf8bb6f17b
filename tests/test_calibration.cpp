// Flash-and-click calibration and output latency, against a real avspeechd: the calibration
// clicks' timeline, who may ask for them, the headless display's flash frames lined up with
// each click (in audio position, and in time against the virtual DAC's own record), the
// server's --output-latency-ms shifting every anchor, and the display's --config file.
// ctest-labels: display
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include "client/net/server_connection.hpp"
#include "common/calibration_mark.hpp"
#include "common/timeline_proto.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace std::chrono_literals;

namespace {

constexpr int kRate = 22050;

std::string temp_path(const std::string& what) {
  return "/tmp/avspeech-calibration-test-" + std::to_string(getpid()) + "-" + what;
}

// A value from one JSON line (numbers, strings, booleans), "" when absent.
std::string field(const std::string& line, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex("\"" + key + "\":(\"[^\"]*\"|-?[0-9.]+|true|false)"))) return "";
  std::string v = m[1];
  if (!v.empty() && v.front() == '"') v = v.substr(1, v.size() - 2);
  return v;
}

pid_t start_display(std::vector<std::string> args) {
  args.insert(args.begin(), AVSPEECH_DISPLAY);
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct LoggedFrame {
  std::int64_t server_ns = 0;
  std::uint64_t utterance = 0;
  SampleIndex position = 0;
  bool playing = false;
  bool flash = false;
};

std::vector<LoggedFrame> read_frame_log(const std::string& path) {
  std::vector<LoggedFrame> frames;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    LoggedFrame f;
    f.server_ns = std::stoll(field(line, "server_ns"));
    f.utterance = std::stoull(field(line, "utterance"));
    f.position = std::stoll(field(line, "position"));
    f.playing = field(line, "state") == "playing";
    f.flash = field(line, "flash") == "true";
    frames.push_back(f);
  }
  return frames;
}

// Whether a display's frame log shows it following the server's clock yet (a frame with a
// server time: before its estimate is ready a display logs 0). Complete lines only: the
// display is still writing.
bool follows_server_clock(const std::string& path) {
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (std::size_t begin = 0, end; (end = text.find('\n', begin)) != std::string::npos; begin = end + 1)
    if (std::stoll(field(text.substr(begin, end - begin), "server_ns")) != 0) return true;
  return false;
}

// The virtual DAC's record (--truth-log): when was sample `s` of utterance `u` heard?
struct Truth {
  explicit Truth(const std::string& path) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    start_ns = std::stoll(field(line, "start_ns"));
    latency_ns = std::stoll(field(line, "latency_ns"));
    frames_per_second = std::stod(field(line, "frames_per_second"));
    while (std::getline(in, line))
      runs.push_back({std::stoll(field(line, "device_frame")), std::stoll(field(line, "frames")),
                      std::stoull(field(line, "utterance")), std::stoll(field(line, "position"))});
  }
  std::optional<double> heard_ns(std::uint64_t u, SampleIndex s) const {
    for (const auto& r : runs)
      if (r.utterance == u && s >= r.position && s < r.position + r.frames)
        return static_cast<double>(start_ns + latency_ns) +
               static_cast<double>(r.device_frame + s - r.position) * 1e9 / frames_per_second;
    return std::nullopt;
  }
  struct Run {
    std::int64_t device_frame, frames;
    std::uint64_t utterance;
    SampleIndex position;
  };
  std::int64_t start_ns = 0, latency_ns = 0;
  double frames_per_second = 0;
  std::vector<Run> runs;
};

v1::Request calibrate_request(std::uint32_t clicks, std::uint32_t interval_ms) {
  v1::Request r;
  r.mutable_calibrate()->set_clicks(clicks);
  r.mutable_calibrate()->set_interval_ms(interval_ms);
  return r;
}

// What a display connection saw of one utterance until its end.
struct Watched {
  UtteranceTimeline timeline{0, kRate};
  std::vector<v1::AudioAnchor> anchors;
  bool ended = false;
};

Watched watch_until_ended(ServerConnection& watcher, std::uint64_t utterance, std::chrono::seconds limit) {
  Watched w;
  w.timeline = UtteranceTimeline(utterance, kRate);
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!w.ended && std::chrono::steady_clock::now() < deadline) {
    auto m = watcher.receive(1s);
    if (!m) continue;
    if (m->has_timeline() && m->timeline().utterance() == utterance) w.timeline.append(from_proto(m->timeline()));
    if (m->has_anchor() && m->anchor().utterance() == utterance) {
      w.anchors.push_back(m->anchor());
      if (m->anchor().reason() == v1::ANCHOR_ENDED) w.ended = true;
    }
  }
  return w;
}

std::vector<SampleIndex> click_marks(const UtteranceTimeline& timeline) {
  std::vector<SampleIndex> marks;
  for (const auto& m : timeline.marks())
    if (m.name == kCalibrationClickMark) marks.push_back(m.position);
  return marks;
}

// Checks one display's flash frames against the clicks; prints the figures.
void check_flashes(const std::string& label, const std::vector<LoggedFrame>& frames, std::uint64_t utterance,
                   const std::vector<SampleIndex>& marks, SampleIndex flash_samples, const Truth& truth,
                   bool every_click_flashes) {
  int outside = 0, flash_frames = 0;
  for (const auto& f : frames) {
    if (!f.flash) continue;
    ++flash_frames;
    const bool inside = f.utterance == utterance && std::any_of(marks.begin(), marks.end(), [&](SampleIndex m) {
                          return f.position >= m && f.position < m + flash_samples;
                        });
    if (!inside) ++outside;
  }
  CHECK(outside == 0);
  int flashed = 0;
  double worst_position_ms = 0, worst_time_ms = -1e9, earliest_time_ms = 1e9;
  for (const SampleIndex mark : marks) {
    // The first frame at or past the click, and the one before it.
    std::size_t i = 0;
    while (i < frames.size() && !(frames[i].utterance == utterance && frames[i].position >= mark)) ++i;
    if (i == frames.size() || i == 0 || !frames[i].flash) {
      INFO(label << ": no flash frame for the click at sample " << mark);
      CHECK(!every_click_flashes);
      continue;
    }
    ++flashed;
    const LoggedFrame& first = frames[i];
    const LoggedFrame& before = frames[i - 1];
    CHECK(!before.flash);
    // One frame's worth of audio: what the clock advanced between this frame and the last.
    const double frame_samples = static_cast<double>(first.server_ns - before.server_ns) * kRate / 1e9;
    const double late_samples = static_cast<double>(first.position - mark);
    INFO(label << ": click at " << mark << ", first flash frame at " << first.position << ", frame's worth "
               << frame_samples);
    CHECK(late_samples >= 0);
    CHECK(late_samples < frame_samples + 1);
    worst_position_ms = std::max(worst_position_ms, late_samples * 1000.0 / kRate);
    // In time, against what the virtual DAC played: the flash is seen from the click on,
    // and no later than one frame after it.
    const auto heard = truth.heard_ns(utterance, mark);
    REQUIRE(heard);
    const double after_ms = (static_cast<double>(first.server_ns) - *heard) / 1e6;
    const double gap_ms = static_cast<double>(first.server_ns - before.server_ns) / 1e6;
    CHECK(test::above("calibration flash: ms after the click is heard", after_ms, -1.0, "ms"));
    CHECK(test::below("calibration flash: ms after the click, less the frame gap", after_ms - gap_ms, 1.0, "ms"));
    worst_time_ms = std::max(worst_time_ms, after_ms);
    earliest_time_ms = std::min(earliest_time_ms, after_ms);
  }
  std::printf("%s: %d flash frames, %d of %zu clicks flashed, first flash frame after its click: at most %.2f ms "
              "of audio; seen %.2f..%.2f ms after the DAC played the click; %d outside a flash\n",
              label.c_str(), flash_frames, flashed, marks.size(), worst_position_ms, earliest_time_ms, worst_time_ms,
              outside);
  if (every_click_flashes) CHECK(flashed == static_cast<int>(marks.size()));
}

}  // namespace

TEST_CASE("calibration clicks: a silent timeline with a mark at each click, and a flash frame for each") {
  const std::string truth_path = temp_path("truth.jsonl");
  test::ServerProcess server({"--truth-log", truth_path});
  ServerConnection::Options watch;
  watch.role = v1::ROLE_DISPLAY;
  ServerConnection watcher(server.address(), watch);

  // Steady frames for "every click flashes" (a flash longer than any frame gap); stalled,
  // irregular frames for the alignment alone.
  const std::string steady_log = temp_path("steady.jsonl"), stalled_log = temp_path("stalled.jsonl");
  const std::vector<std::string> common = {"--server", server.address(), "--headless", "--width", "96", "--height",
                                           "72", "--calibrate", "--duration", "10", "--log-level", "warning"};
  auto steady_args = common, stalled_args = common;
  steady_args.insert(steady_args.end(), {"--fps", "50", "--flash-ms", "250", "--frame-log", steady_log});
  stalled_args.insert(stalled_args.end(), {"--fps", "50", "--flash-ms", "80", "--simulate-stalls", "--seed", "7",
                                           "--frame-log", stalled_log});
  const pid_t steady = start_display(steady_args);
  const pid_t stalled = start_display(stalled_args);
  // The first click sounds 0.5 s into the utterance: both displays must be following the
  // server's clock before it is asked for (a fixed 1.5 s was once too short for the steady
  // display, under the sanitizers on a busy machine, and its first click had no flash).
  // The displays run 10 s, the clicks take 4.7 s from the request: so within 4 s.
  const auto ready_by = std::chrono::steady_clock::now() + 4s;
  while (!(follows_server_clock(steady_log) && follows_server_clock(stalled_log)) &&
         std::chrono::steady_clock::now() < ready_by)
    std::this_thread::sleep_for(50ms);
  REQUIRE(follows_server_clock(steady_log));
  REQUIRE(follows_server_clock(stalled_log));

  ServerConnection control(server.address(), {});
  const auto answer = control.await_answer(control.send(calibrate_request(6, 700)), 5s);
  REQUIRE(answer.has_result());
  REQUIRE(answer.result().has_calibrate());
  const auto utterance = answer.result().calibrate().utterance();
  const Watched w = watch_until_ended(watcher, utterance, 15s);
  REQUIRE(w.ended);

  // The owner gets the utterance's events like speech's.
  std::vector<v1::UtteranceEvent::Kind> kinds;
  for (int i = 0; i < 20 && (kinds.empty() || kinds.back() != v1::UtteranceEvent::FINISHED); ++i)
    if (auto m = control.receive(1s); m && m->has_utterance_event() && m->utterance_event().utterance() == utterance)
      kinds.push_back(m->utterance_event().kind());
  CHECK(kinds == std::vector<v1::UtteranceEvent::Kind>{v1::UtteranceEvent::STARTED, v1::UtteranceEvent::FINISHED});

  // Silence throughout, a mark at each click, clicks an interval apart.
  REQUIRE(w.timeline.finished());
  const auto marks = click_marks(w.timeline);
  REQUIRE(marks.size() == 6);
  for (std::size_t k = 1; k < marks.size(); ++k) CHECK(marks[k] - marks[k - 1] == 700 * kRate / 1000);
  CHECK(w.timeline.covered_end() == marks.back() + 700 * kRate / 1000);
  for (const auto& p : w.timeline.phonemes()) CHECK(p.is_pause());
  for (const auto& v : w.timeline.visemes()) CHECK(v.viseme == Viseme::sil);

  CHECK(wait_exit(steady) == 0);
  CHECK(wait_exit(stalled) == 0);
  server.terminate();  // writes the truth log
  const Truth truth(truth_path);

  // The clicks themselves: the DAC played utterance sample `mark` as the click's first,
  // loudest sample (checked through the record's timing only: it keeps no samples).
  REQUIRE(truth.heard_ns(utterance, marks.front()));

  // A flash's length in samples as the display converts it (rounded: 250 ms is 5,512.5 samples,
  // so 5,513; cut to 5,512, a frame at the last lit sample counted as outside, once in a run).
  const auto flash_samples = [](int ms) { return duration_to_samples(std::chrono::milliseconds(ms), kRate); };
  check_flashes("steady 50 fps, 250 ms flash", read_frame_log(steady_log), utterance, marks, flash_samples(250),
                truth, true);
  check_flashes("stalled frames, 80 ms flash", read_frame_log(stalled_log), utterance, marks, flash_samples(80),
                truth, false);
  std::remove(steady_log.c_str());
  std::remove(stalled_log.c_str());
  std::remove(truth_path.c_str());
}

TEST_CASE("Calibrate needs control rights: displays only with the control token") {
  test::ServerProcess server({"--token", "secret"});
  ServerConnection::Options display;
  display.role = v1::ROLE_DISPLAY;
  {
    ServerConnection plain(server.address(), display);
    const auto a = plain.await_answer(plain.send(calibrate_request(2, 300)), 5s);
    REQUIRE(a.has_error());
    CHECK(a.error().code() == v1::ERROR_UNAUTHORIZED);
  }
  {
    display.token = "wrong";
    ServerConnection wrong(server.address(), display);
    const auto a = wrong.await_answer(wrong.send(calibrate_request(2, 300)), 5s);
    REQUIRE(a.has_error());
    CHECK(a.error().code() == v1::ERROR_UNAUTHORIZED);
  }
  ServerConnection::Options control;
  control.token = "secret";
  ServerConnection controller(server.address(), control);
  {
    display.token = "secret";
    ServerConnection trusted(server.address(), display);
    const auto a = trusted.await_answer(trusted.send(calibrate_request(2, 300)), 5s);
    REQUIRE(a.has_result());
    CHECK(a.result().calibrate().utterance() > 0);
    // ... but a display still may not speak.
    v1::Request speak;
    speak.mutable_speak()->set_text("no");
    CHECK(trusted.await_answer(trusted.send(speak), 5s).error().code() == v1::ERROR_UNAUTHORIZED);
  }
  SECTION("bad arguments are refused, like a bad Speak") {
    CHECK(controller.await_answer(controller.send(calibrate_request(2, 50)), 5s).error().code() ==
          v1::ERROR_INVALID_ARGUMENT);
    CHECK(controller.await_answer(controller.send(calibrate_request(100000, 500)), 5s).error().code() ==
          v1::ERROR_INVALID_ARGUMENT);
  }
  SECTION("queued behind speech, in order, and stopped by stop") {
    v1::Request speak;
    speak.mutable_speak()->set_text("One moment.");
    const auto first = controller.await_answer(controller.send(speak), 5s);
    const auto clicks = controller.await_answer(controller.send(calibrate_request(3, 500)), 5s);
    REQUIRE(first.has_result());
    REQUIRE(clicks.has_result());
    CHECK(clicks.result().calibrate().utterance() > first.result().speak().utterance());
    CHECK(clicks.result().calibrate().queue_position() >= 1);
    v1::Request stop;
    stop.mutable_stop();
    CHECK(controller.await_answer(controller.send(stop), 5s).has_result());
    bool cancelled = false;
    for (int i = 0; i < 30 && !cancelled; ++i)
      if (auto m = controller.receive(200ms); m && m->has_utterance_event())
        cancelled = m->utterance_event().utterance() == clicks.result().calibrate().utterance() &&
                    m->utterance_event().kind() == v1::UtteranceEvent::CANCELLED;
    CHECK(cancelled);
  }
}

TEST_CASE("a display with the control token asks for calibration clicks itself") {
  test::ServerProcess server({"--token", "secret"});
  const std::string log = temp_path("self.jsonl");
  const pid_t pid = start_display({"--server", server.address(), "--token", "secret", "--headless", "--width", "64",
                                   "--height", "48", "--fps", "50", "--calibrate", "--calibration-clicks", "2",
                                   "--calibration-interval-ms", "300", "--flash-ms", "150", "--duration", "5",
                                   "--frame-log", log, "--log-level", "warning"});
  CHECK(wait_exit(pid) == 0);
  const auto frames = read_frame_log(log);
  std::map<std::uint64_t, int> flashes;  // per utterance: it asks again once the clicks are heard
  for (const auto& f : frames)
    if (f.flash) ++flashes[f.utterance];
  std::printf("self-calibrating display: %zu frames, flashes in %zu calibration utterances\n", frames.size(),
              flashes.size());
  CHECK(flashes.size() >= 2);
  std::remove(log.c_str());
}

TEST_CASE("--output-latency-ms moves every published DAC time later by exactly that much") {
  const std::string truth_path = temp_path("latency-truth.jsonl");
  test::ServerProcess server({"--output-latency-ms", "250", "--truth-log", truth_path});
  ServerConnection::Options watch;
  watch.role = v1::ROLE_DISPLAY;
  ServerConnection watcher(server.address(), watch);
  ServerConnection control(server.address(), {});
  v1::Request speak;
  speak.mutable_speak()->set_text("A slow speaker adds its own delay.");
  const auto answer = control.await_answer(control.send(speak), 5s);
  REQUIRE(answer.has_result());
  const auto utterance = answer.result().speak().utterance();
  const Watched w = watch_until_ended(watcher, utterance, 15s);
  REQUIRE(w.ended);
  std::optional<std::int64_t> started_event_ns;
  for (int i = 0; i < 20 && !started_event_ns; ++i)
    if (auto m = control.receive(1s); m && m->has_utterance_event() &&
                                      m->utterance_event().kind() == v1::UtteranceEvent::STARTED)
      started_event_ns = m->utterance_event().server_time_ns();
  server.terminate();
  const Truth truth(truth_path);

  double worst_ms = 0;
  int checked = 0;
  for (const auto& a : w.anchors) {
    if (a.state() != v1::PLAYBACK_PLAYING) continue;
    const auto heard = truth.heard_ns(utterance, a.position());
    REQUIRE(heard);
    const double shift_ms = (static_cast<double>(a.server_time_ns()) - *heard) / 1e6;
    worst_ms = std::max(worst_ms, std::abs(shift_ms - 250.0));
    ++checked;
  }
  std::printf("output latency 250 ms: %d playing anchors, worst |anchor - DAC truth - 250 ms| = %.4f ms\n", checked,
              worst_ms);
  CHECK(checked >= 2);
  CHECK(test::below("output latency 250 ms: worst anchor shift error", worst_ms, 0.5, "ms"));
  // The utterance's STARTED event waits for the shifted moment too.
  REQUIRE(started_event_ns);
  CHECK(*started_event_ns == w.anchors.front().server_time_ns());
  std::remove(truth_path.c_str());
}

TEST_CASE("avspeech-display --config: the file's options, the command line winning") {
  test::ServerProcess server;
  const std::string config = temp_path("display.conf"), from_file = temp_path("file-frames.jsonl"),
                    from_command_line = temp_path("cli-frames.jsonl");
  {
    std::ofstream out(config);
    out << "# a kiosk's display\n"
        << "server = " << server.address() << "\n"
        << "name = configured-display\n"
        << "headless = true\n"
        << "width = 64\nheight = 48\nfps = 25\n"
        << "calibrate = true\n"
        << "frame-log = " << from_file << "\n"
        << "duration = 30\n"
        << "log-level = warning\n";
  }
  CHECK(wait_exit(start_display({"--config", config, "--frame-log", from_command_line, "--duration", "1.5"})) == 0);
  CHECK(!std::filesystem::exists(from_file));
  const auto frames = read_frame_log(from_command_line);
  CHECK(frames.size() > 10);
  CHECK(frames.size() < 30 * 25);  // the command line's duration
  // From the file: the server, the name, and the switch `headless` (without it there is
  // no screen to open here, and the display would have failed).
  CHECK(server.log().find("display \"configured-display\" connected") != std::string::npos);

  SECTION("an unknown option in the file, or a missing file, is an error") {
    std::ofstream(config, std::ios::app) << "no-such-option = 1\n";
    CHECK(wait_exit(start_display({"--config", config})) == 2);
    CHECK(wait_exit(start_display({"--config", temp_path("missing.conf")})) == 2);
  }
  std::remove(config.c_str());
  std::remove(from_command_line.c_str());
}

TEST_CASE("avspeech calibrate queues clicks and waits until they have been heard") {
  test::ServerProcess server;
  const auto r = test::run_command(std::string(AVSPEECH_CLI) + " calibrate --server " + server.address() +
                                   " --clicks 2 --interval-ms 300");
  CHECK(r.status == 0);
  CHECK(r.out.find("\"calibrate\":{\"utterance\":\"1\"}") != std::string::npos);
  CHECK(r.out.find("\"kind\":\"STARTED\"") != std::string::npos);
  CHECK(r.out.find("\"kind\":\"FINISHED\"") != std::string::npos);
  const auto bad = test::run_command(std::string(AVSPEECH_CLI) + " calibrate --server " + server.address() +
                                     " --interval-ms 20");
  CHECK(bad.status == 1);
  CHECK(bad.out.find("ERROR_INVALID_ARGUMENT") != std::string::npos);
}
