// PortAudio through a real sound server: a private PulseAudio whose default sink is a null
// sink (tests/scripts/start-pulseaudio.sh), reached through ALSA's "default" PCM. While an
// utterance plays, parec records the null sink's monitor. The recording must contain the
// very samples that were played, and the audio clock, read every few ms, must advance at
// the real playback rate and never go backwards.
// ctest-labels: audio
// ctest-link: avspeech_acoustic
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <dlfcn.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench/acoustic/fft.hpp"
#include "common/speech_engine/audio/portaudio_sink.hpp"
#include "common/speech_engine/playback/sink_writer.hpp"
#include "common/speech_engine/playback/timeline_store.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/private_pulseaudio.hpp"
#include "tests/support/test_support.hpp"

extern char** environ;

using namespace avspeech;
using namespace std::chrono_literals;

namespace {

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

// PortAudio's ALSA probing (Pa_Initialize) loads ALSA's a52 plugin, hence libavcodec and
// with it libgomp and libpixman, and Pa_Terminate unloads them again: under LeakSanitizer
// what their constructors allocated then shows as ~12 KB leaked from "<unknown module>".
// Holding these two loaded for the whole process keeps that memory reachable.
void pin_unloaded_libraries() {
  for (const char* library : {"libgomp.so.1", "libpixman-1.so.0"}) dlopen(library, RTLD_NOW | RTLD_NODELETE);
}

// parec recording the default sink's monitor into a file: raw s16le mono at `rate`.
class Recorder {
 public:
  Recorder(const std::filesystem::path& file, int rate) : file_(file) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const std::string err = file.string() + ".err";
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const std::string rate_arg = "--rate=" + std::to_string(rate);
    // A short fragment: the data reaches the file within ~20 ms of being played, and the
    // null sink renders in blocks of at most that (it otherwise renders up to 2 s at once).
    // timeout(1) ends parec should this process die without stopping it (it passes our
    // SIGTERM on to parec).
    std::vector<std::string> args = {"timeout", "120", "parec", "--device=@DEFAULT_MONITOR@", "--raw",
                                     "--format=s16le", "--channels=1", rate_arg, "--latency-msec=20",
                                     "--client-name=avspeech-test"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int e = posix_spawnp(&pid_, "timeout", &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (e != 0) throw std::runtime_error("cannot start parec: " + std::string(std::strerror(e)));
  }
  ~Recorder() {
    stop();
    std::error_code ignored;
    std::filesystem::remove(file_, ignored);
    std::filesystem::remove(file_.string() + ".err", ignored);
  }
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  std::uintmax_t bytes() const {
    std::error_code e;
    const auto n = std::filesystem::file_size(file_, e);
    return e ? 0 : n;
  }
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  std::string errors() const {
    std::ifstream in(file_.string() + ".err");
    return trim(std::string(std::istreambuf_iterator<char>(in), {}));
  }
  std::vector<std::int16_t> samples() const {
    std::ifstream in(file_, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    std::vector<std::int16_t> out(bytes.size() / 2);
    for (std::size_t i = 0; i < out.size(); ++i)
      out[i] = static_cast<std::int16_t>(static_cast<std::uint8_t>(bytes[2 * i]) |
                                         (static_cast<std::uint8_t>(bytes[2 * i + 1]) << 8));
    return out;
  }

 private:
  std::filesystem::path file_;
  pid_t pid_ = -1;
};

// Feeds the utterance into the sink through a SinkWriter and keeps the exact samples fed.
class PlayAndKeep final : public UtteranceConsumer {
 public:
  PlayAndKeep(AudioSink& sink, std::shared_ptr<TimelineListener> listener) : writer_(sink, std::move(listener)) {}
  void on_started(UtteranceId id, int sample_rate, const VoiceInfo& voice) override {
    writer_.on_started(id, sample_rate, voice);
  }
  void on_timeline(UtteranceId id, const TimelineChunk& chunk) override { writer_.on_timeline(id, chunk); }
  bool on_audio(UtteranceId id, std::span<const std::int16_t> samples, const std::atomic<bool>& cancelled) override {
    if (!writer_.on_audio(id, samples, cancelled)) return false;
    samples_.insert(samples_.end(), samples.begin(), samples.end());
    return true;
  }
  void on_finished(UtteranceId id, const SynthesisOutcome& outcome) override {
    writer_.on_finished(id, outcome);
    outcome_ = outcome;
    done_.set_value();
  }
  std::future<void> done() { return done_.get_future(); }
  // Read only after done() is ready.
  const std::vector<std::int16_t>& samples() const { return samples_; }
  const SynthesisOutcome& outcome() const { return outcome_; }

 private:
  SinkWriter writer_;
  std::vector<std::int16_t> samples_;
  SynthesisOutcome outcome_;
  std::promise<void> done_;
};

using avspeech::acoustic::fft;

struct Match {
  double peak = 0;          // normalized cross-correlation at the best lag
  std::size_t lag = 0;      // where `played` starts in `recording`, in samples
  double runner_up = 0;     // best value more than 50 ms away from the peak
};

// Normalized cross-correlation of `played` against every full-overlap position in
// `recording`: sum(x*y) / (|x| |y over the window|).
Match best_match(const std::vector<std::int16_t>& played, const std::vector<std::int16_t>& recording, int rate) {
  Match m;
  if (played.empty() || recording.size() < played.size()) return m;
  std::size_t n = 1;
  while (n < recording.size() + played.size()) n <<= 1;
  std::vector<std::complex<double>> x(n), y(n);
  for (std::size_t i = 0; i < played.size(); ++i) x[i] = played[i];
  for (std::size_t i = 0; i < recording.size(); ++i) y[i] = recording[i];
  fft(x, false);
  fft(y, false);
  for (std::size_t i = 0; i < n; ++i) y[i] *= std::conj(x[i]);
  fft(y, true);  // y[L] = sum_i played[i] * recording[L + i]
  double xx = 0;
  for (auto s : played) xx += static_cast<double>(s) * s;
  std::vector<double> prefix(recording.size() + 1, 0.0);
  for (std::size_t i = 0; i < recording.size(); ++i)
    prefix[i + 1] = prefix[i] + static_cast<double>(recording[i]) * recording[i];
  const std::size_t lags = recording.size() - played.size() + 1;
  std::vector<double> ncc(lags, 0.0);
  for (std::size_t lag = 0; lag < lags; ++lag) {
    const double yy = prefix[lag + played.size()] - prefix[lag];
    if (yy > 0 && xx > 0) ncc[lag] = y[lag].real() / std::sqrt(xx * yy);
    if (ncc[lag] > m.peak) m = {ncc[lag], lag, 0};
  }
  const auto far = static_cast<std::size_t>(rate / 20);
  for (std::size_t lag = 0; lag < lags; ++lag)
    if ((lag + far < m.lag || lag > m.lag + far) && ncc[lag] > m.runner_up) m.runner_up = ncc[lag];
  return m;
}

struct Fit {
  double slope = 0, intercept = 0, max_residual = 0;
};

Fit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i]; sy += y[i]; sxx += x[i] * x[i]; sxy += x[i] * y[i];
  }
  Fit f;
  f.slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  f.intercept = (sy - f.slope * sx) / n;
  for (std::size_t i = 0; i < x.size(); ++i)
    f.max_residual = std::max(f.max_residual, std::abs(y[i] - (f.intercept + f.slope * x[i])));
  return f;
}

struct ClockReading {
  ServerTime time;
  AudioClock::Reading reading;
};

// One utterance played through a fresh PortAudioSink while parec records.
struct Attempt {
  std::string sink;
  UtteranceId id = 0;
  std::vector<std::int16_t> played, recording;
  std::vector<ClockReading> readings;
  std::vector<AudioAnchor> anchors;
  std::vector<std::pair<ServerTime, std::uintmax_t>> growth;  // the parec file's size over time
  AudioAnchor started, ended;
  std::uint64_t timing_jumps = 0;  // device stalls PortAudio's DAC times showed while it played
  double largest_jump_ms = 0;
};

Attempt play_and_record(SpeechEngine& engine, int rate) {
  Attempt out;
  // The sink's default latency unless AVSPEECH_TEST_LATENCY_MS asks for another.
  const char* latency_ms = std::getenv("AVSPEECH_TEST_LATENCY_MS");
  PortAudioSink sink(PortAudioSink::Options{rate, "", latency_ms ? std::atof(latency_ms) / 1000 : 0.0});
  out.sink = sink.description();

  const auto file = std::filesystem::temp_directory_path() /
                    ("avspeech-test-parec-" + std::to_string(getpid()) + ".raw");
  Recorder recorder(file, rate);
  // Wait until parec really records (100 ms of data) before anything is played.
  const ServerTime parec_give_up = server_now() + 10s;
  while (recorder.bytes() < static_cast<std::uintmax_t>(rate / 10 * 2)) {
    if (!recorder.running()) FAIL("parec exited: " << recorder.errors());
    if (server_now() > parec_give_up) FAIL("parec records nothing after 10 s: " << recorder.errors());
    std::this_thread::sleep_for(5ms);
  }

  auto player = std::make_shared<PlayAndKeep>(sink, std::make_shared<TimelineStore>());
  auto done = player->done();
  SpeechRequest request;
  request.text = "The quick brown fox jumps over the lazy dog. Then it runs all the way home, because it is late.";
  const std::uint64_t jumps_before = sink.timing_jumps();
  out.id = engine.submit(request, player);

  // Poll the clock every few ms, as a server session would, until the end is heard. The
  // parec file's growth is sampled too: it dates the recording on the server's clock.
  std::optional<AudioAnchor> started, ended;
  const ServerTime give_up = server_now() + 60s;
  for (;;) {
    const ServerTime now = server_now();
    for (const AudioAnchor& a : sink.clock().poll(now)) {
      out.anchors.push_back(a);
      if (a.utterance != out.id) continue;
      if (a.reason == AudioAnchor::Reason::started && !started) started = a;
      if (a.reason == AudioAnchor::Reason::ended) ended = a;
      REQUIRE(a.reason != AudioAnchor::Reason::stopped);
    }
    out.readings.push_back({now, sink.clock().at(now)});
    const auto bytes = recorder.bytes();
    if (out.growth.empty() || bytes != out.growth.back().second) out.growth.emplace_back(now, bytes);
    // The tail must reach the null sink, its monitor and the file too.
    if (ended && now > ended->server_time + 300ms) break;
    if (now > give_up) FAIL("no 'ended' anchor within 60 s (" << out.anchors.size() << " anchors)");
    std::this_thread::sleep_for(3ms);
  }
  recorder.stop();
  out.timing_jumps = sink.timing_jumps() - jumps_before;
  out.largest_jump_ms = sink.largest_timing_jump_s() * 1e3;
  REQUIRE(done.wait_for(10s) == std::future_status::ready);
  REQUIRE(player->outcome().end == SynthesisOutcome::End::completed);
  REQUIRE(started);
  REQUIRE(ended);
  out.started = *started;
  out.ended = *ended;
  out.played = player->samples();
  out.recording = recorder.samples();
  return out;
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one, five;
  in >> one >> five;
  return one + " " + five;
}

// Where the recording puts the utterance's first and last sample on the server's clock,
// minus where the clock's 'started' and 'ended' anchors put them. Independent of PortAudio
// but coarse: monitor data reaches the file up to a parec fragment / null sink block
// (20 ms) ahead of its nominal play time.
struct Dating {
  double start_error_ms = 0, end_error_ms = 0;
  double recording_rate = 0;  // how fast the file grew, samples per second of server time
};

Dating date_recording(const Attempt& a, const Match& m, int rate) {
  std::vector<double> offsets;  // server ns - nominal ns of the recording's first sample
  for (const auto& [t, bytes] : a.growth)
    if (bytes > 0) offsets.push_back(static_cast<double>(to_ns(t)) - static_cast<double>(bytes / 2) * 1e9 / rate);
  Dating d;
  if (offsets.empty()) return d;
  std::sort(offsets.begin(), offsets.end());
  const double first_sample_ns = offsets[offsets.size() / 2];
  const double start_ns = first_sample_ns + static_cast<double>(m.lag) * 1e9 / rate;
  const double end_ns = start_ns + static_cast<double>(a.played.size()) * 1e9 / rate;
  d.start_error_ms = (start_ns - static_cast<double>(to_ns(a.started.server_time))) / 1e6;
  d.end_error_ms = (end_ns - static_cast<double>(to_ns(a.ended.server_time))) / 1e6;
  std::vector<double> t, n;
  for (const auto& [time, bytes] : a.growth) {
    t.push_back(static_cast<double>((time - a.growth.front().first).count()) * 1e-9);
    n.push_back(static_cast<double>(bytes / 2));
  }
  d.recording_rate = fit_line(t, n).slope;
  return d;
}

// The clock's positions for the utterance: a line fitted over the 'playing' readings, and
// any step backwards anywhere.
struct ClockFit {
  std::size_t readings = 0;
  double span_s = 0;
  Fit fit;
  std::size_t steps_back = 0;
  double worst_step_back = 0;
};

ClockFit fit_clock(const Attempt& a) {
  std::vector<double> t, position;
  ClockFit c;
  double last = -1;
  for (const ClockReading& r : a.readings) {
    if (r.reading.utterance != a.id) continue;
    if (r.reading.position < last) {
      ++c.steps_back;
      c.worst_step_back = std::max(c.worst_step_back, last - r.reading.position);
    }
    last = r.reading.position;
    if (r.reading.state != PlaybackState::playing) continue;
    t.push_back(static_cast<double>((r.time - a.started.server_time).count()) * 1e-9);
    position.push_back(r.reading.position);
  }
  c.readings = t.size();
  if (t.size() < 2) return c;
  c.span_s = t.back() - t.front();
  c.fit = fit_line(t, position);
  return c;
}

// A clean play measures 0.9866 or 0.9999 (parec's 44.1 kHz -> 22.05 kHz decimation falls
// between or on the null sink's samples); a skip of a few ms anywhere shifts the rest of
// the utterance and has measured 0.93 and below.
constexpr double kIntact = 0.95;
constexpr int kAttempts = 3;

}  // namespace

TEST_CASE("PortAudio plays through PulseAudio: the null sink hears the utterance and the clock keeps real time") {
  test::start_private_pulseaudio();
  pin_unloaded_libraries();

  SpeechEngine& engine = test::shared_engine();
  const int rate = engine.sample_rate();
  REQUIRE(rate == 22050);

  // The audio path (PortAudio's thread, ALSA's pulse plugin and its thread, the daemon)
  // can be starved on a loaded machine: the device stalls (its DAC times jump) and the
  // sound skips, which is no fault of the code under test. Such an attempt is reported
  // and played again; one that plays cleanly must pass every check, and three starved
  // attempts in a row fail the test (a broken DAC time mapping would look like that too).
  std::optional<Attempt> clean;
  Match match;
  std::vector<std::string> skipped;
  for (int attempt = 1; attempt <= kAttempts && !clean; ++attempt) {
    Attempt a = play_and_record(engine, rate);
    const Match m = best_match(a.played, a.recording, rate);
    const Dating d = date_recording(a, m, rate);
    const ClockFit c = fit_clock(a);
    std::printf("attempt %d: sink %s\n", attempt, a.sink.c_str());
    std::printf("  utterance %llu: %zu samples (%.3f s) played; recording %zu samples (%.3f s)\n",
                static_cast<unsigned long long>(a.id), a.played.size(), static_cast<double>(a.played.size()) / rate,
                a.recording.size(), static_cast<double>(a.recording.size()) / rate);
    for (const AudioAnchor& x : a.anchors)
      std::printf("  anchor %-9s utterance %llu position %7lld state %-7s rate %.3f Hz at %+9.3f ms\n",
                  reason_name(x.reason), static_cast<unsigned long long>(x.utterance),
                  static_cast<long long>(x.position), state_name(x.state),
                  static_cast<double>(x.rate_millihertz) / 1000,
                  static_cast<double>((x.server_time - a.started.server_time).count()) / 1e6);
    std::printf("  anchors: 'started' to 'ended' %.4f s for %.4f s of audio\n",
                static_cast<double>((a.ended.server_time - a.started.server_time).count()) * 1e-9,
                static_cast<double>(a.played.size()) / rate);
    std::printf("  cross-correlation: peak %.5f at lag %zu samples (%.2f ms into the recording); best elsewhere %.5f\n",
                m.peak, m.lag, static_cast<double>(m.lag) * 1000.0 / rate, m.runner_up);
    std::printf("  recording dates sample 0 at %+.1f ms from the 'started' anchor, the end at %+.1f ms from 'ended' "
                "(+-20 ms); the file grew at %.2f samples/s\n",
                d.start_error_ms, d.end_error_ms, d.recording_rate);
    std::printf("  clock: %zu 'playing' readings over %.3f s; position slope %.2f samples/s (%+.3f%% of %d); "
                "max residual %.1f samples (%.2f ms); %zu steps back (worst %.2f samples)\n",
                c.readings, c.span_s, c.fit.slope, (c.fit.slope / rate - 1) * 100, rate, c.fit.max_residual,
                c.fit.max_residual * 1000 / rate, c.steps_back, c.worst_step_back);
    std::printf("  device timing: %llu jumps of PortAudio's DAC times while playing (largest %.1f ms)\n",
                static_cast<unsigned long long>(a.timing_jumps), a.largest_jump_ms);
    if (m.peak >= kIntact && a.timing_jumps == 0) {
      clean = std::move(a);
      match = m;
    } else {
      char why[256];
      std::snprintf(why, sizeof why, "attempt %d: correlation peak %.5f, %llu device stalls (largest %.1f ms), "
                    "load average %s", attempt, m.peak, static_cast<unsigned long long>(a.timing_jumps),
                    a.largest_jump_ms, load_average().c_str());
      skipped.push_back(why);
      std::printf("  => the audio path was starved: %s%s\n", why, attempt < kAttempts ? "; playing it again" : "");
    }
    std::fflush(stdout);
  }
  if (!clean) {
    std::string why;
    for (const auto& s : skipped) why += "\n  " + s;
    FAIL("no attempt played cleanly (the sound skipped or the device stalled every time)" << why);
  }
  const Attempt& a = *clean;

  // (a) The recording holds exactly the samples played, in one place.
  CHECK(match.peak >= kIntact);
  CHECK(match.runner_up < match.peak - 0.2);
  // The clock's 'started' and 'ended' agree with the recording's own dating (coarse: it
  // catches a clock that is off by a device stall, not by a millisecond).
  const Dating d = date_recording(a, match, rate);
  CHECK(test::below("PortAudio: |started - recording's start|", std::abs(d.start_error_ms), 50, "ms"));
  CHECK(test::below("PortAudio: |ended - recording's end|", std::abs(d.end_error_ms), 50, "ms"));
  CHECK(a.ended.position == static_cast<SampleIndex>(a.played.size()));
  CHECK(a.ended.state == PlaybackState::stopped);

  // (b) The clock advances at the real playback rate and never goes back, not even by a
  // fraction of a sample. (A re-fit that moves the line later is slewed, not stepped, after a
  // 6.8-sample step back once failed this under the sanitizers; an end is dated where the
  // line before it arrives, after a 0.93-sample step back at an 'ended' anchor did.)
  const ClockFit c = fit_clock(a);
  REQUIRE(c.readings > 100);
  CHECK(test::below("PortAudio: |clock rate / nominal - 1|", std::abs(c.fit.slope / rate - 1), 0.01, ""));
  INFO("worst step back " << c.worst_step_back << " samples");
  CHECK(c.steps_back == 0);

  std::printf("RESULT: correlation peak %.5f, lag %.2f ms; clock slope %.2f samples/s (%+.3f%%), %zu steps back; "
              "dating %+.1f / %+.1f ms; %zu attempt(s) skipped\n",
              match.peak, static_cast<double>(match.lag) * 1000.0 / rate, c.fit.slope, (c.fit.slope / rate - 1) * 100,
              c.steps_back, d.start_error_ms, d.end_error_ms, skipped.size());
}
