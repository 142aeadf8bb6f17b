// avspeechd's live input (--input-device): what a PortAudio input device hears is cut into
// utterances by its level and played, with its lips, like any other utterance. The segmenter on
// its own (onset, pre-roll, hangover, the longest utterance); then the whole path through a real
// sound server: a private PulseAudio (tests/scripts/start-pulseaudio.sh) with a second null sink
// whose monitor avspeechd records (ALSA's "pulse" device, PULSE_SOURCE naming the monitor) while
// paplay plays festival's speech into it and parec records the same monitor as the reference of
// when the speech was there. A display must get the utterance's timeline, its audible span as
// long as the speech's; the utterance must be heard within a bound of the speech and finish once
// the speech has ended and the hangover passed. What the service refuses is dropped and counted;
// and a device that does not exist stops avspeechd with a clear error.
// ctest-labels: audio
// ctest-link: avspeech_live
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "client/net/server_connection.hpp"
#include "common/speech_engine/listen/audio_input_settings.hpp"
#include "common/timeline_proto.hpp"
#include "server/live/voice_segmenter.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/client_options.hpp"
#include "tests/support/festival_speech.hpp"
#include "tests/support/private_pulseaudio.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/test_support.hpp"

extern char** environ;

using namespace avspeech;
using namespace std::chrono_literals;
using live::SegmentStep;
using live::VoiceSegmenter;
namespace fs = std::filesystem;

namespace {

// PortAudio's ALSA probing loads ALSA's a52 plugin (hence libavcodec, libgomp and libpixman)
// and Pa_Terminate unloads it again, so under LeakSanitizer what those libraries' constructors
// allocated shows as ~12 KB leaked from "<unknown module>" at avspeechd's exit, with
// --output portaudio as with --input-device (tests/test_portaudio_pulse.cpp pins them in its
// own process; avspeechd has no reason to). Leak checking is off for the daemons that open a
// PortAudio device here; the other tests check avspeechd's own leaks on the virtual sink.
constexpr const char* kPortAudioLeaksOff = "ASAN_OPTIONS=detect_leaks=0:halt_on_error=1";


constexpr int kRate = 16000;      // the capture's (avspeechd's --input-rate default)
constexpr int kSinkRate = 22050;  // the virtual sink's, which the timelines count in

// The language avspeechd is told the live voice speaks (--input-voice); empty: the default
// voice's, English, whose lips come from phone recognition. ("de" would take them from the
// loudness alone, which needs no recognizer.)
const char* const kInputVoice = "";

const LiveInputSettings& shipped() { return shipped_audio_input_settings().live; }

std::int64_t frames_of(std::chrono::milliseconds d) { return d.count() * kRate / 1000; }

// A 300 Hz tone at `dbfs` (RMS), or near-silence (-80 dBFS of noise) for `dbfs` <= -80.
void append_sound(std::vector<std::int16_t>& out, std::chrono::milliseconds length, double dbfs) {
  const double amplitude = 32768 * std::pow(10, dbfs / 20) * std::sqrt(2.0);
  unsigned seed = 12345;
  for (std::int64_t i = 0; i < frames_of(length); ++i) {
    seed = seed * 1103515245 + 12345;
    const double noise = (static_cast<double>((seed >> 16) & 0x7fff) / 0x7fff - 0.5) * 6;
    const double tone = dbfs > -80 ? amplitude * std::sin(2 * std::numbers::pi * 300 * static_cast<double>(out.size()) / kRate) : 0;
    out.push_back(static_cast<std::int16_t>(std::lround(tone + noise)));
  }
}

// Feeds `audio` to a segmenter in 10 ms reads, as the live input's drains do.
std::vector<SegmentStep> segment(const std::vector<std::int16_t>& audio, const LiveInputSettings& settings = shipped()) {
  VoiceSegmenter segmenter(settings, kRate, 1);
  std::vector<SegmentStep> steps;
  for (std::size_t at = 0; at < audio.size(); at += kRate / 100)
    segmenter.add(std::span(audio).subspan(at, std::min<std::size_t>(kRate / 100, audio.size() - at)), steps);
  return steps;
}

struct Utterance {
  std::uint64_t first_frame = 0, frames = 0;
  bool closed = false;
};

// The utterances the steps make, checking that each one's audio follows on without a gap.
std::vector<Utterance> utterances_of(const std::vector<SegmentStep>& steps) {
  std::vector<Utterance> out;
  for (const auto& step : steps) {
    if (step.kind == SegmentStep::Kind::open) {
      out.push_back({step.first_frame, step.samples.size(), false});
      continue;
    }
    REQUIRE(!out.empty());
    REQUIRE(!out.back().closed);
    CHECK(step.first_frame == out.back().first_frame + out.back().frames);
    out.back().frames += step.samples.size();
    out.back().closed = step.kind == SegmentStep::Kind::close;
  }
  return out;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

// A null sink of this test's own in the shared test server, removed again at the end: the
// default sink (which other tests play into, and the server's own output) is left alone.
class NullSink {
 public:
  explicit NullSink(std::string name) : name_(std::move(name)) {
    const auto loaded = test::run_command("pactl load-module module-null-sink sink_name=" + name_ +
                                          " sink_properties=device.description=" + name_ + " 2>&1");
    if (loaded.status != 0) FAIL("cannot load a null sink: " << loaded.out);
    module_ = trim(loaded.out);
  }
  ~NullSink() { test::run_command("pactl unload-module " + module_ + " 2>&1"); }
  NullSink(const NullSink&) = delete;
  NullSink& operator=(const NullSink&) = delete;
  const std::string& name() const { return name_; }

 private:
  std::string name_, module_;
};

// paplay playing a file into a sink, in the background.
class Player {
 public:
  Player(const fs::path& wav, const std::string& sink) {
    std::vector<std::string> args = {"paplay", "--device=" + sink, "--latency-msec=20", "--client-name=avspeech-test",
                                     wav.string()};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    started_ = server_now();
    if (const int e = posix_spawnp(&pid_, "paplay", nullptr, nullptr, argv.data(), environ); e != 0)
      FAIL("cannot start paplay: " << std::strerror(e));
  }
  ~Player() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
  }
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  ServerTime started() const { return started_; }
  // When paplay was seen to have exited (its audio drained), once it has.
  std::optional<ServerTime> ended() {
    if (pid_ > 0) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        ended_ = server_now();
        exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
    }
    return ended_;
  }
  int exit_status() const { return exit_status_; }

 private:
  pid_t pid_ = -1;
  ServerTime started_;
  std::optional<ServerTime> ended_;
  int exit_status_ = -1;
};

// parec recording a sink's monitor with a short fragment, each 10 ms frame's level dated by
// when it arrived (within a fragment, ~10 ms, of when the sink rendered it): the reference for
// when the speech really entered the sink, which paplay's start says only to within a second
// (its stream sometimes starts ~0.8 s late on the shared test server).
class MonitorRecorder {
 public:
  explicit MonitorRecorder(const std::string& sink) {
    int fds[2];
    if (pipe(fds) != 0) FAIL("pipe failed");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
    std::vector<std::string> args = {"parec", "--device=" + sink + ".monitor", "--raw", "--format=s16le",
                                     "--channels=1", "--rate=" + std::to_string(kRate), "--latency-msec=10",
                                     "--client-name=avspeech-test-reference"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int e = posix_spawnp(&pid_, "parec", &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (e != 0) {
      close(fds[0]);
      FAIL("cannot start parec: " << std::strerror(e));
    }
    fd_ = fds[0];
    reader_ = std::thread([this] { read_all(); });
  }
  ~MonitorRecorder() {
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
    reader_.join();
    close(fd_);
  }
  MonitorRecorder(const MonitorRecorder&) = delete;
  MonitorRecorder& operator=(const MonitorRecorder&) = delete;

  struct Frame {
    ServerTime at;  // when its last sample arrived: within a fragment (~10 ms) of its rendering
    double db;
  };
  std::vector<Frame> frames() {
    std::lock_guard lock(mutex_);
    return frames_;
  }
  bool recording() {
    std::lock_guard lock(mutex_);
    return !frames_.empty();
  }

 private:
  void read_all() {
    std::vector<std::int16_t> frame;
    char buffer[4096];
    std::string carry;
    for (;;) {
      const ssize_t n = read(fd_, buffer, sizeof buffer);
      if (n <= 0) return;
      const ServerTime now = server_now();
      carry.append(buffer, static_cast<std::size_t>(n));
      std::size_t at = 0;
      for (; at + 1 < carry.size(); at += 2) {
        frame.push_back(static_cast<std::int16_t>(static_cast<std::uint8_t>(carry[at]) |
                                                  (static_cast<std::uint8_t>(carry[at + 1]) << 8)));
        if (frame.size() < kRate / 100) continue;
        std::lock_guard lock(mutex_);
        frames_.push_back({now, live::level_dbfs(frame)});
        frame.clear();
      }
      carry.erase(0, at);
    }
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  std::thread reader_;
  std::mutex mutex_;
  std::vector<Frame> frames_;
};

// Where the first and the last 10 ms frame of `samples` at least `db` loud end, in seconds.
std::pair<double, double> loud_span(const std::vector<std::int16_t>& samples, double db) {
  double first = -1, last = -1;
  for (std::size_t at = 0; at + kRate / 100 <= samples.size(); at += kRate / 100)
    if (live::level_dbfs(std::span(samples).subspan(at, kRate / 100)) >= db) {
      if (first < 0) first = static_cast<double>(at + kRate / 100) / kRate;
      last = static_cast<double>(at + kRate / 100) / kRate;
    }
  return {first, last};
}

double seconds_between(ServerTime from, ServerTime to) { return static_cast<double>((to - from).count()) * 1e-9; }

}  // namespace

TEST_CASE("the segmenter: voice opens an utterance with its pre-roll, silence closes it after the hangover") {
  const LiveInputSettings& s = shipped();
  std::vector<std::int16_t> audio;
  append_sound(audio, 1000ms, -90);
  append_sound(audio, 20ms, -10);  // a click: too short to be voice
  append_sound(audio, 980ms, -90);
  const auto voice_from = static_cast<std::uint64_t>(audio.size());
  append_sound(audio, 1500ms, -25);
  append_sound(audio, 200ms, -45);  // a soft stretch: below the onset, above the release
  append_sound(audio, 500ms, -25);
  const auto voice_to = static_cast<std::uint64_t>(audio.size());
  append_sound(audio, 2000ms, -90);

  const auto steps = segment(audio);
  const auto utterances = utterances_of(steps);
  REQUIRE(utterances.size() == 1);
  const Utterance& u = utterances.front();
  CHECK(u.closed);
  // It starts a pre-roll before the onset was confirmed (onset after the voice began).
  const auto onset_confirmed = voice_from + static_cast<std::uint64_t>(frames_of(s.onset));
  CHECK(u.first_frame == onset_confirmed - static_cast<std::uint64_t>(frames_of(s.pre_roll)));
  // It ends the hangover after the voice did (to within a level frame).
  const auto end = u.first_frame + u.frames;
  CHECK(end >= voice_to + static_cast<std::uint64_t>(frames_of(s.hangover)));
  CHECK(end <= voice_to + static_cast<std::uint64_t>(frames_of(s.hangover + s.frame)));
  // In between, pieces of piece_ms.
  for (const auto& step : steps)
    if (step.kind == SegmentStep::Kind::append)
      CHECK(step.samples.size() == static_cast<std::size_t>(frames_of(s.piece)));
}

TEST_CASE("the segmenter: talk that goes on is cut at the longest utterance and continues at once") {
  LiveInputSettings s = shipped();
  s.max_utterance = 2000ms;
  std::vector<std::int16_t> audio;
  append_sound(audio, 500ms, -90);
  append_sound(audio, 5000ms, -25);
  append_sound(audio, 1000ms, -90);
  const auto utterances = utterances_of(segment(audio, s));
  REQUIRE(utterances.size() == 3);
  for (std::size_t i = 0; i + 1 < utterances.size(); ++i) {
    CHECK(utterances[i].frames == static_cast<std::uint64_t>(frames_of(s.max_utterance)));
    // No gap, no overlap: the next one starts where this one ended, without a pre-roll.
    CHECK(utterances[i + 1].first_frame == utterances[i].first_frame + utterances[i].frames);
  }
  CHECK(utterances.back().closed);
}

TEST_CASE("the segmenter: a pre-roll never reaches back into the utterance before") {
  const LiveInputSettings& s = shipped();
  std::vector<std::int16_t> audio;
  append_sound(audio, 500ms, -90);
  append_sound(audio, 500ms, -25);
  append_sound(audio, s.hangover + 20ms, -90);  // closes the first one, then 20 ms of quiet
  append_sound(audio, 500ms, -25);
  append_sound(audio, 1000ms, -90);
  const auto utterances = utterances_of(segment(audio));
  REQUIRE(utterances.size() == 2);
  CHECK(utterances[1].first_frame >= utterances[0].first_frame + utterances[0].frames);
  CHECK(utterances[1].first_frame - (utterances[0].first_frame + utterances[0].frames) <
        static_cast<std::uint64_t>(frames_of(s.pre_roll)));
}

TEST_CASE("live input: speech played into a PulseAudio sink is captured, played and lip-synced as an utterance") {
  test::start_private_pulseaudio();
  const NullSink sink("avspeech_live_" + std::to_string(getpid()));
  const test::TempDir dir("avspeech-live");
  const test::FestivalSpeech speech = test::festival_say(
      "Good morning. The doctor will see you in five minutes, please take a seat.", "kal", dir.path(), "receptionist");
  REQUIRE(speech.format.sample_rate == kRate);
  // Where festival's speech sounds, in the file: from its first phone to the end of its last.
  double sound_from = -1, sound_to = 0;
  for (const auto& p : speech.phones) {
    if (p.phone == "pau") continue;
    if (sound_from < 0) sound_from = p.start_s;
    sound_to = p.end_s;
  }
  REQUIRE(sound_from >= 0);

  test::Launch launch;
  launch.environment.push_back("PULSE_SOURCE=" + sink.name() + ".monitor");
  launch.environment.push_back(kPortAudioLeaksOff);
  std::vector<std::string> arguments = {"--input-device", "pulse"};
  if (*kInputVoice) arguments.insert(arguments.end(), {"--input-voice", kInputVoice});
  // The virtual sink unless AVSPEECH_TEST_LIVE_OUTPUT=portaudio asks for the sound server's
  // default sink (the whole path through real devices, for measuring it).
  if (const char* output = std::getenv("AVSPEECH_TEST_LIVE_OUTPUT")) arguments.insert(arguments.end(), {"--output", output});
  test::ServerProcess server(arguments, launch);
  // The live input starts after the server writes its port: wait for its line.
  REQUIRE(test::wait_until([&] { return server.log().find("live: capturing from") != std::string::npos; }, 5s));
  ServerConnection display(server.address(), test::client_options(v1::ROLE_DISPLAY, "live input"));
  ServerConnection control(server.address(), test::client_options(v1::ROLE_CONTROL, "live input"));
  v1::Request subscribe;
  subscribe.mutable_subscribe();
  REQUIRE(control.await_answer(control.send(subscribe), 5s).has_result());

  MonitorRecorder reference(sink.name());
  REQUIRE(test::wait_until([&] { return reference.recording(); }, 5s));
  Player player(speech.wav, sink.name());
  std::uint64_t utterance = 0;
  std::vector<std::uint64_t> others;
  UtteranceTimeline timeline(0, kSinkRate);
  std::optional<v1::UtteranceEvent> started, ended;
  std::vector<v1::AudioAnchor> anchors;
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (!(ended && timeline.finished()) && std::chrono::steady_clock::now() < deadline) {
    player.ended();
    while (auto m = display.receive(1ms)) {
      if (m->has_anchor()) {
        anchors.push_back(m->anchor());
        continue;
      }
      if (!m->has_timeline()) continue;
      if (utterance == 0) utterance = m->timeline().utterance();  // nothing else speaks
      if (m->timeline().utterance() != utterance) continue;
      if (timeline.id() != utterance) timeline = UtteranceTimeline(utterance, kSinkRate);
      timeline.append(from_proto(m->timeline()));
    }
    if (auto m = control.receive(ended ? 0ms : 10ms); m && m->has_utterance_event()) {
      const v1::UtteranceEvent& e = m->utterance_event();
      if (utterance == 0) utterance = e.utterance();
      if (e.utterance() != utterance) {
        others.push_back(e.utterance());
        continue;
      }
      if (e.kind() == v1::UtteranceEvent::STARTED) started = e;
      if (e.kind() == v1::UtteranceEvent::FINISHED || e.kind() == v1::UtteranceEvent::CANCELLED ||
          e.kind() == v1::UtteranceEvent::FAILED)
        ended = e;
    }
  }
  const std::optional<ServerTime> played_to = player.ended();
  INFO(server.log());
  REQUIRE(played_to);
  CHECK(player.exit_status() == 0);
  REQUIRE(started);
  REQUIRE(ended);
  INFO("the utterance ended: " << ended->message());
  std::printf("live input: FINISHED says: %s\n", ended->message().c_str());
  REQUIRE(ended->kind() == v1::UtteranceEvent::FINISHED);
  CHECK(others.empty());  // one sentence pause (0.45 s) is shorter than the hangover: one utterance
  INFO("the timeline covers " << timeline.covered_end() << " samples");
  REQUIRE(timeline.finished());

  // Its lips: phonemes that sound, over a span as long as the speech's.
  const auto& phonemes = timeline.phonemes();
  const auto first = std::find_if(phonemes.begin(), phonemes.end(), [](const auto& p) { return !p.is_pause(); });
  const auto last = std::find_if(phonemes.rbegin(), phonemes.rend(), [](const auto& p) { return !p.is_pause(); });
  REQUIRE(first != phonemes.end());
  const double heard_from = static_cast<double>(first->start) / kSinkRate;
  const double heard_to = static_cast<double>(last->end()) / kSinkRate;
  const std::size_t sounding = static_cast<std::size_t>(
      std::count_if(phonemes.begin(), phonemes.end(), [](const auto& p) { return !p.is_pause(); }));
  std::printf("live input: festival's speech sounds %.3f..%.3f s of its file (%.3f s); the utterance's timeline "
              "(%zu phonemes, %zu sounding) %.3f..%.3f s (%.3f s) of its %.3f s\n",
              sound_from, sound_to, sound_to - sound_from, phonemes.size(), sounding, heard_from, heard_to,
              heard_to - heard_from, static_cast<double>(timeline.covered_end()) / kSinkRate);
  CHECK(sounding >= 5);

  // Its lips were recognized in time: the look-ahead (live.look_ahead_ms) is all the
  // recognizer has, and where it ran out the lips follow the loudness alone, which the
  // FINISHED event counts. Seen: none, in the normal build and under the sanitizers alike
  // (before the finder's hold was fitted to the look-ahead, 4,052 ms of a 5 s utterance).
  CHECK_THAT(ended->message(), Catch::Contains("lips from phone recognition"));
  const std::string& ended_note = ended->message();
  const std::size_t too_late = ended_note.find(" ms of its audio came too late");
  const double forced_ms = too_late == std::string::npos
                               ? 0.0
                               : std::stod(ended_note.substr(ended_note.find_last_not_of("0123456789", too_late - 1) + 1));
  const double utterance_ms = static_cast<double>(timeline.covered_end()) * 1000 / kSinkRate;
  CHECK(test::below("live input: share of the utterance whose lips came too late for the look-ahead",
                    forced_ms / utterance_ms, 0.10, ""));

  // When the speech entered the sink: its loud frames as the reference recording dates them,
  // matched to the same frames of the file.
  constexpr double kLoud = -30;
  const auto [file_first, file_last] = loud_span(speech.samples, kLoud);
  const auto recorded = reference.frames();
  const auto first_loud = std::find_if(recorded.begin(), recorded.end(), [](const auto& f) { return f.db >= kLoud; });
  const auto last_loud = std::find_if(recorded.rbegin(), recorded.rend(), [](const auto& f) { return f.db >= kLoud; });
  REQUIRE(first_loud != recorded.end());
  const ServerTime file_start = first_loud->at - Nanoseconds(static_cast<std::int64_t>(file_first * 1e9));
  const ServerTime file_start_by_end = last_loud->at - Nanoseconds(static_cast<std::int64_t>(file_last * 1e9));
  std::printf("live input: the reference recording dates the file's start %.0f ms after paplay started (%.0f ms by its "
              "end)\n",
              seconds_between(player.started(), file_start) * 1000,
              seconds_between(player.started(), file_start_by_end) * 1000);
  // The sound server may fall behind real time on a busy machine (seen: 249 ms over this 5 s
  // file, under the sanitizers with a build beside them): what is captured is then that much
  // longer, and so is the utterance. More than a second means the recording is broken.
  const double slip = seconds_between(file_start, file_start_by_end);
  CHECK(std::abs(slip) < 1.0);
  CHECK(test::below("live input: |audible span - speech span as the sink played it|",
                    std::abs((heard_to - heard_from) - (sound_to - sound_from + slip)), 0.25, "s"));

  // The delay from capture to the DAC: where the utterance's first sample lies in the file (the
  // segmenter run on the file itself, after silence, as it ran on the capture, to within a
  // level frame) from when that entered the monitored sink, to STARTED, when it was heard.
  std::vector<std::int16_t> quiet_then_speech(kRate, 0);
  quiet_then_speech.insert(quiet_then_speech.end(), speech.samples.begin(), speech.samples.end());
  const auto steps = segment(quiet_then_speech);
  REQUIRE(!steps.empty());
  REQUIRE(steps.front().kind == SegmentStep::Kind::open);
  const double utterance_from = static_cast<double>(steps.front().first_frame) / kRate - 1.0;  // in the file
  const ServerTime captured_at = file_start + Nanoseconds(static_cast<std::int64_t>(utterance_from * 1e9));
  const double delay_s = seconds_between(captured_at, from_ns(started->server_time_ns()));
  const std::string log = server.log();
  const auto said = log.find("live: utterance ");
  std::printf("live input: the utterance starts %.3f s into the file and is heard %.0f ms after that entered the "
              "monitored sink%s%s\n",
              utterance_from, delay_s * 1000, said == std::string::npos ? "" : "; the server says: ",
              said == std::string::npos ? "" : log.substr(said, log.find('\n', said) - said).c_str());
  CHECK(test::below("live input: delay from the monitored sink to the DAC", delay_s, 0.8, "s"));
  // The look-ahead at least (or the pre-roll, when it is the longer).
  CHECK(delay_s > static_cast<double>(std::max(shipped().look_ahead, shipped().pre_roll).count()) / 1000);

  // It finished after the speech ended and the hangover passed, and not long after.
  const ServerTime speech_end = file_start + Nanoseconds(static_cast<std::int64_t>(sound_to * 1e9));
  const double finished_after_s = seconds_between(speech_end, from_ns(ended->server_time_ns()));
  std::printf("live input: FINISHED %.0f ms after the speech's last sound entered the monitored sink (hangover %lld "
              "ms); paplay exited %.0f ms after it\n",
              finished_after_s * 1000, static_cast<long long>(shipped().hangover.count()),
              seconds_between(speech_end, *played_to) * 1000);
  std::printf("live input: STARTED to FINISHED %.3f s for %.3f s of audio\n",
              static_cast<double>(ended->server_time_ns() - started->server_time_ns()) * 1e-9,
              static_cast<double>(timeline.covered_end()) / kSinkRate);
  // Where the sink ran dry inside the utterance (the engine held its audio back): each is a gap
  // in the sound and makes the rest of it later.
  double dry_ms = 0;
  std::string dry;
  for (std::size_t i = 0; i < anchors.size(); ++i) {
    if (anchors[i].utterance() != utterance || anchors[i].reason() != v1::ANCHOR_UNDERRUN) continue;
    const auto recovered = std::find_if(anchors.begin() + static_cast<std::ptrdiff_t>(i), anchors.end(), [](const auto& a) {
      return a.reason() == v1::ANCHOR_RECOVERED;
    });
    if (recovered == anchors.end()) continue;
    const double ms = static_cast<double>(recovered->server_time_ns() - anchors[i].server_time_ns()) / 1e6;
    dry_ms += ms;
    dry += (dry.empty() ? "" : ", ") + std::to_string(std::llround(ms)) + " ms at " +
           std::to_string(std::llround(static_cast<double>(anchors[i].position()) * 1000 / kSinkRate)) + " ms";
  }
  std::printf("live input: the sink ran dry for %.0f ms inside the utterance (%s)\n", dry_ms, dry.c_str());
  // The look-ahead's promise: the sound is never held back longer. (A pause longer than the
  // look-ahead used to starve the sink until the next phoneme began: 100-340 ms each time.)
  CHECK(test::below("live input: the sink ran dry inside the utterance", dry_ms, 100.0, "ms"));
  CHECK(finished_after_s * 1000 > static_cast<double>(shipped().hangover.count()));
  CHECK(test::below("live input: FINISHED after the speech's end", finished_after_s, 2.0, "s"));

  CHECK(server.terminate() == 0);
  CHECK(server.log().find("live: stopped after 1 utterances; 0 ms of captured audio refused") != std::string::npos);
}

TEST_CASE("live input: what the service refuses (its queue is full) is dropped, said once in the log and counted") {
  test::start_private_pulseaudio();
  const NullSink sink("avspeech_live_refused_" + std::to_string(getpid()));
  const test::TempDir dir("avspeech-live-refused");
  const test::FestivalSpeech speech = test::festival_say("Please take a seat.", "kal", dir.path(), "receptionist");
  test::Launch launch;
  launch.environment.push_back("PULSE_SOURCE=" + sink.name() + ".monitor");
  launch.environment.push_back(kPortAudioLeaksOff);
  test::ServerProcess server({"--input-device", "pulse", "--max-queued-utterances", "1"}, launch);
  REQUIRE(test::wait_until([&] { return server.log().find("live: capturing from") != std::string::npos; }, 5s));
  // The kiosk's own speech fills the queue for longer than the live voice lasts.
  ServerConnection control(server.address(), test::client_options(v1::ROLE_CONTROL, "live input"));
  v1::Request speak;
  speak.mutable_speak()->set_text("This announcement is long enough to keep the queue full while somebody speaks "
                                  "into the live input, so the service has no room for what they say.");
  REQUIRE(control.await_answer(control.send(speak), 5s).has_result());

  {
    Player player(speech.wav, sink.name());
    REQUIRE(test::wait_until([&] { return player.ended().has_value(); }, 10s));
  }
  const auto hangover = std::chrono::duration_cast<std::chrono::milliseconds>(shipped().hangover);
  std::this_thread::sleep_for(hangover + 300ms);  // the voice's utterance would have closed by now
  CHECK(server.terminate() == 0);
  const std::string log = server.log();
  INFO(log);
  CHECK(test::lines_with(log, "live: the speech service refused live audio").size() == 1);
  const auto stopped = log.find("live: stopped after 0 utterances; ");
  REQUIRE(stopped != std::string::npos);
  const long long refused_ms = std::atoll(log.c_str() + stopped + std::strlen("live: stopped after 0 utterances; "));
  const double speech_ms = static_cast<double>(speech.samples.size()) * 1000 / speech.format.sample_rate;
  std::printf("live input: %lld ms of captured audio refused and dropped; the speech lasts %.0f ms\n", refused_ms,
              speech_ms);
  // The voice, less what lay below the onset, and its hangover.
  CHECK(static_cast<double>(refused_ms) > speech_ms * 0.6);
}

TEST_CASE("live input: an input device that does not exist stops avspeechd at start with a clear error") {
  test::start_private_pulseaudio();
  const auto run = test::run_command(std::string(kPortAudioLeaksOff) + " timeout 20 " + test::daemon_path() +
                                     " --input-device no-such-microphone-here --output virtual --listen 127.0.0.1:0 2>&1");
  INFO(run.out);
  CHECK(run.status == 2);
  CHECK(run.out.find("--input-device: no PortAudio input device named \"no-such-microphone-here\"") !=
        std::string::npos);
  CHECK(run.out.find("PortAudio's input devices: ") != std::string::npos);  // what it could have named
}
