// Audio from elsewhere over real TCP (issue 24, docs/protocol.md section 8.3): speech that
// festival made (not eSpeak NG), sent to avspeechd as PCM with and without its transcript, at
// rates other than the sink's, from a file, a pipe and the Python client; a sender that vanishes
// mid-stream; and bad input, each refused with a clear error while the server goes on.
// ctest-labels: server
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <google/protobuf/util/json_util.h>

#include "client/net/server_connection.hpp"
#include "common/timeline_proto.hpp"
#include "tests/support/client_options.hpp"
#include "tests/support/festival_speech.hpp"
#include "tests/support/piped_process.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/temp_dir.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
using test::FestivalSpeech;
using test::ServerProcess;
namespace fs = std::filesystem;

namespace {

constexpr int kSinkRate = 22050;  // eSpeak NG's, which the virtual sink plays at

ServerConnection::Options as(v1::Role role) { return test::client_options(role, "any voice"); }

// Festival's files and the test's own, removed when the binary exits.
const fs::path& work_dir() {
  static const test::TempDir folder("avspeech-any-voice");
  return folder.path();
}

// Festival's speech, made once per text and voice for the whole run.
const FestivalSpeech& festival(const std::string& text, const std::string& voice) {
  static std::map<std::pair<std::string, std::string>, FestivalSpeech> made;
  auto it = made.find({text, voice});
  if (it == made.end())
    it = made.emplace(std::pair{text, voice},
                      test::festival_say(text, voice, work_dir(), voice + std::to_string(made.size())))
             .first;
  return it->second;
}

std::string bytes_of(const std::vector<std::int16_t>& samples) {
  std::string out(samples.size() * 2, '\0');
  for (std::size_t i = 0; i < samples.size(); ++i) {
    out[2 * i] = static_cast<char>(samples[i] & 0xFF);
    out[2 * i + 1] = static_cast<char>((samples[i] >> 8) & 0xFF);
  }
  return out;
}

void subscribe(ServerConnection& control) {
  v1::Request r;
  r.mutable_subscribe();
  REQUIRE(control.await_answer(control.send(r), 5s).has_result());
}

v1::Request open_request(int rate, const std::string& transcript = {}, const std::string& voice = {}) {
  v1::Request r;
  r.mutable_open_audio()->mutable_format()->set_sample_rate(rate);
  r.mutable_open_audio()->set_transcript(transcript);
  r.mutable_open_audio()->set_voice(voice);
  return r;
}

v1::Envelope append(ServerConnection& control, std::uint64_t stream, const std::string& pcm, bool close = false) {
  v1::Request r;
  if (close) {
    r.mutable_close_audio()->set_stream(stream);
    r.mutable_close_audio()->set_pcm(pcm);
  } else {
    r.mutable_append_audio()->set_stream(stream);
    r.mutable_append_audio()->set_pcm(pcm);
  }
  return control.await_answer(control.send(r), 5s);
}

// Opens an audio stream and sends `pcm` in pieces of `piece_ms`, then closes it. Its utterance.
std::uint64_t send_audio(ServerConnection& control, int rate, const std::string& pcm, const std::string& transcript = {},
                         const std::string& voice = {}, int piece_ms = 100) {
  const v1::Envelope opened = control.await_answer(control.send(open_request(rate, transcript, voice)), 5s);
  REQUIRE(opened.has_result());
  const std::uint64_t id = opened.result().audio().utterance();
  const std::size_t piece = static_cast<std::size_t>(rate * piece_ms / 1000 * 2);
  for (std::size_t at = 0; at < pcm.size(); at += piece) REQUIRE(append(control, id, pcm.substr(at, piece)).has_result());
  const v1::Envelope closed = append(control, id, {}, true);
  REQUIRE(closed.has_result());
  CHECK(closed.result().audio_state().closed());
  CHECK(closed.result().audio_state().received_ms() == pcm.size() / 2 * 1000 / static_cast<std::size_t>(rate));
  return id;
}

// What a display assembles of one utterance, and the end event a subscribed control client got.
struct Seen {
  UtteranceTimeline timeline{0, kSinkRate};
  std::optional<v1::UtteranceEvent> end;
};

Seen watch(ServerConnection& display, ServerConnection& control, std::uint64_t utterance,
           std::chrono::milliseconds limit = 30s) {
  Seen seen;
  seen.timeline = UtteranceTimeline(utterance, kSinkRate);
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while ((!seen.timeline.finished() || !seen.end) && std::chrono::steady_clock::now() < deadline) {
    // (A receive with no time at all may return before it has looked at the socket.)
    while (auto m = display.receive(5ms))
      if (m->has_timeline() && m->timeline().utterance() == utterance) seen.timeline.append(from_proto(m->timeline()));
    if (auto m = control.receive(5ms))
      if (m->has_utterance_event() && m->utterance_event().utterance() == utterance) {
        const auto kind = m->utterance_event().kind();
        if (kind == v1::UtteranceEvent::FINISHED || kind == v1::UtteranceEvent::CANCELLED ||
            kind == v1::UtteranceEvent::FAILED)
          seen.end = m->utterance_event();
      }
  }
  return seen;
}

// The audio's length at the sink's rate.
SampleIndex at_sink_rate(const FestivalSpeech& speech) {
  return static_cast<SampleIndex>(std::llround(static_cast<double>(speech.samples.size()) * kSinkRate /
                                               speech.format.sample_rate));
}

std::size_t sounding_phonemes(const UtteranceTimeline& t) {
  return static_cast<std::size_t>(std::count_if(t.phonemes().begin(), t.phonemes().end(),
                                                [](const PhonemeSegment& p) { return !p.is_pause(); }));
}

bool shows(const UtteranceTimeline& t, Viseme v) {
  return std::any_of(t.visemes().begin(), t.visemes().end(), [&](const VisemeSegment& s) { return s.viseme == v; });
}

const std::string kBilabials = "Bob met a pale brown bear by the pub.";

}  // namespace

TEST_CASE("festival's speech with its transcript, and without, plays with a timeline that covers it") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  subscribe(control);

  SECTION("with the transcript, at 16 kHz: the transcript's words, aligned") {
    const FestivalSpeech& speech = festival(kBilabials, "kal");
    const std::uint64_t id = send_audio(control, speech.format.sample_rate, bytes_of(speech.samples), kBilabials);
    const Seen seen = watch(display, control, id);
    REQUIRE(seen.end);
    CHECK(seen.end->kind() == v1::UtteranceEvent::FINISHED);
    CHECK_THAT(seen.end->message(), Catch::Contains("transcript"));
    REQUIRE(seen.timeline.finished());
    // Sample 0 is the first sample sent: the timeline is as long as the audio, at the sink's rate.
    CHECK(std::abs(seen.timeline.covered_end() - at_sink_rate(speech)) <= 64);
    std::vector<std::string> words;
    for (const auto& w : seen.timeline.words()) words.push_back(kBilabials.substr(w.text_begin, w.text_length));
    CHECK(words == std::vector<std::string>{"Bob", "met", "a", "pale", "brown", "bear", "by", "the", "pub"});
    CHECK(sounding_phonemes(seen.timeline) >= 20);
    CHECK(shows(seen.timeline, Viseme::PP));
  }
  SECTION("without it, at 32 kHz: recognized phones") {
    const FestivalSpeech& speech = festival(kBilabials, "slt");
    const std::uint64_t id = send_audio(control, speech.format.sample_rate, bytes_of(speech.samples));
    const Seen seen = watch(display, control, id);
    REQUIRE(seen.end);
    CHECK(seen.end->kind() == v1::UtteranceEvent::FINISHED);
    CHECK_THAT(seen.end->message(), Catch::Contains("recognition"));
    REQUIRE(seen.timeline.finished());
    CHECK(std::abs(seen.timeline.covered_end() - at_sink_rate(speech)) <= 64);
    CHECK(seen.timeline.words().empty());
    CHECK(sounding_phonemes(seen.timeline) >= 10);
    CHECK(shows(seen.timeline, Viseme::PP));
  }
  SECTION("in a language the recognizer does not know: the loudness") {
    const FestivalSpeech& speech = festival(kBilabials, "kal");
    const std::uint64_t id = send_audio(control, speech.format.sample_rate, bytes_of(speech.samples), {}, "de");
    const Seen seen = watch(display, control, id);
    REQUIRE(seen.end);
    CHECK_THAT(seen.end->message(), Catch::Contains("loudness"));
    CHECK(shows(seen.timeline, Viseme::aa));
  }
}

TEST_CASE("a pipe of raw PCM (avspeech say --audio -) and the Python client's speak_audio play in sync") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  subscribe(control);
  const FestivalSpeech& speech = festival("Hello from a pipe.", "kal");

  SECTION("the CLI reads raw PCM from standard input as it comes") {
    test::PipedProcess cli({AVSPEECH_CLI, "say", "--server", server.address(), "--audio", "-", "--audio-format", "16000"});
    // Written as a live source writes: 20 ms at a time, at about the speed it plays.
    REQUIRE(cli.trickle(bytes_of(speech.samples), 640, 10ms));
    cli.close_input();
    REQUIRE(cli.wait(30s) == 0);
    CHECK_THAT(cli.out(), Catch::Contains("FINISHED"));
  }
  SECTION("the Python client sends a WAV file") {
    const std::string script = "import sys; sys.path.insert(0, '" AVSPEECH_PYTHON_DIR "')\n"
                               "import avspeech_client as ac\n"
                               "ac.load_protocol('" AVSPEECH_PYTHON_GENERATED "')\n"
                               "c = ac.Connection('127.0.0.1', " + std::to_string(server.port()) + ")\n"
                               "c.hello(ac.pb.ROLE_CONTROL, 'python')\n"
                               "e = c.speak_audio('" + speech.wav.string() + "', transcript='Hello from a pipe.')\n"
                               "print(ac.pb.UtteranceEvent.Kind.Name(e.kind), e.utterance)\n";
    test::PipedProcess python({"/usr/bin/python3", "-c", script});
    python.close_input();
    REQUIRE(python.wait(30s) == 0);
    CHECK_THAT(python.out(), Catch::StartsWith("FINISHED"));
  }
  // Either way the display got the whole utterance's timeline, as long as the audio.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  std::optional<UtteranceTimeline> timeline;
  while (!(timeline && timeline->finished()) && std::chrono::steady_clock::now() < deadline)
    if (auto m = display.receive(50ms); m && m->has_timeline()) {
      if (!timeline) timeline.emplace(m->timeline().utterance(), kSinkRate);
      timeline->append(from_proto(m->timeline()));
    }
  REQUIRE(timeline);
  REQUIRE(timeline->finished());
  CHECK(std::abs(timeline->covered_end() - at_sink_rate(speech)) <= 64);
}

TEST_CASE("a sender that vanishes mid-stream: what arrived plays, the utterance ends, others are served") {
  ServerProcess server;
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection observer(server.address(), as(v1::ROLE_CONTROL));
  subscribe(observer);
  const FestivalSpeech& speech = festival(kBilabials, "kal");
  const std::string pcm = bytes_of(speech.samples);
  const std::size_t half = pcm.size() / 2 / 2 * 2;
  std::uint64_t id = 0;
  {
    ServerConnection sender(server.address(), as(v1::ROLE_CONTROL));
    const v1::Envelope opened = sender.await_answer(sender.send(open_request(16000, kBilabials)), 5s);
    REQUIRE(opened.has_result());
    id = opened.result().audio().utterance();
    // A piece that ends inside a frame: the rest of that frame never comes.
    REQUIRE(append(sender, id, pcm.substr(0, half + 1)).has_result());
  }
  const Seen seen = watch(display, observer, id);
  REQUIRE(seen.end);
  CHECK(seen.end->kind() == v1::UtteranceEvent::FINISHED);
  REQUIRE(seen.timeline.finished());
  CHECK(std::abs(seen.timeline.covered_end() - static_cast<SampleIndex>(half / 2) * kSinkRate / 16000) <= 64);
  CHECK_THAT(server.log(), Catch::Contains("ended without closing it"));
  v1::Request speak;
  speak.mutable_speak()->set_text("Still here.");
  const v1::Envelope answer = observer.await_answer(observer.send(speak), 5s);
  REQUIRE(answer.has_result());
  CHECK(watch(display, observer, answer.result().speak().utterance()).end->kind() == v1::UtteranceEvent::FINISHED);
}

TEST_CASE("bad audio input gets a clear error and disturbs nothing") {
  ServerProcess server;
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  const auto refusal = [&](const v1::Request& r) {
    const v1::Envelope answer = control.await_answer(control.send(r), 5s);
    REQUIRE(answer.has_error());
    return answer.error();
  };
  SECTION("formats the server does not take") {
    v1::Request r = open_request(5);
    CHECK_THAT(refusal(r).message(), Catch::Contains("sample rate is 5 Hz"));
    r = open_request(16000);
    r.mutable_open_audio()->mutable_format()->set_channels(9);
    CHECK_THAT(refusal(r).message(), Catch::Contains("9 channels"));
    r.mutable_open_audio()->clear_format();
    CHECK_THAT(refusal(r).message(), Catch::Contains("needs its format"));
    // A look-ahead too short for any finder, or one that would keep a caller waiting for seconds.
    r = open_request(16000);
    r.mutable_open_audio()->set_look_ahead_ms(50);
    CHECK_THAT(refusal(r).message(), Catch::Contains("look_ahead_ms is 50; it must be 100 to 2000"));
    r.mutable_open_audio()->set_look_ahead_ms(60000);
    CHECK(refusal(r).code() == v1::ERROR_INVALID_ARGUMENT);
    r = open_request(16000, "Hello.", "no-such-voice");
    CHECK(refusal(r).code() == v1::ERROR_INVALID_ARGUMENT);
    CHECK_THAT(refusal(r).message(), Catch::Contains("unknown voice"));
  }
  SECTION("a piece over the limit, a close inside a frame, another's stream, a stream that is not there") {
    const v1::Envelope opened = control.await_answer(control.send(open_request(16000)), 5s);
    REQUIRE(opened.has_result());
    const std::uint64_t id = opened.result().audio().utterance();
    v1::Request big;
    big.mutable_append_audio()->set_stream(id);
    big.mutable_append_audio()->set_pcm(std::string((1 << 20) + 2, '\0'));
    CHECK(refusal(big).code() == v1::ERROR_TOO_LARGE);
    ServerConnection other(server.address(), as(v1::ROLE_CONTROL));
    const v1::Envelope stolen = append(other, id, std::string(320, '\0'));
    REQUIRE(stolen.has_error());
    CHECK_THAT(stolen.error().message(), Catch::Contains("belongs to another connection"));
    CHECK_THAT(append(control, 999999, "").error().message(), Catch::Contains("no audio stream 999999"));
    const v1::Envelope truncated = append(control, id, std::string(321, '\0'), true);
    REQUIRE(truncated.has_error());
    CHECK_THAT(truncated.error().message(), Catch::Contains("inside a frame"));
  }
  SECTION("audio sent much faster than it plays is refused beyond the stream's buffer, nothing half taken") {
    const v1::Envelope opened = control.await_answer(control.send(open_request(8000, {}, "de")), 5s);
    REQUIRE(opened.has_result());
    const std::uint64_t id = opened.result().audio().utterance();
    const std::string second(16000, '\0');  // 1 s at 8 kHz
    std::uint64_t taken = 0;
    std::optional<v1::Error> full;
    // Besides the stream's 30 s, the engine holds what it took last (up to 30 s more, sent
    // while it was busy with the piece before) and the sink's ring (3 s) before it waits for
    // the sound to play. So up to about 63 s can be accepted: 60 once were, under the
    // sanitizers, where the engine is slower (a clean clone's CI failed so). 120 s cannot be.
    for (int i = 0; i < 120 && !full; ++i) {
      const v1::Envelope answer = append(control, id, second);
      if (answer.has_error()) full = answer.error();
      else taken = answer.result().audio_state().received_ms();
    }
    REQUIRE(full);
    CHECK(full->code() == v1::ERROR_QUEUE_FULL);
    CHECK_THAT(full->message(), Catch::Contains("faster than it plays"));
    CHECK(taken % 1000 == 0);  // whole pieces only
    CHECK(taken >= 30000);     // the stream's buffer (30 s) and what the engine took
    v1::Request stop;
    stop.mutable_stop()->set_utterance(id);
    REQUIRE(control.await_answer(control.send(stop), 5s).has_result());
  }
  SECTION("a transcript that is not what is spoken: the audio plays, and the end event says so") {
    ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
    subscribe(control);
    const FestivalSpeech& speech = festival(kBilabials, "kal");
    const std::uint64_t id = send_audio(control, 16000, bytes_of(speech.samples),
                                        "Listen, the kettle is whistling in the kitchen.");
    const Seen seen = watch(display, control, id);
    REQUIRE(seen.end);
    CHECK(seen.end->kind() == v1::UtteranceEvent::FINISHED);
    CHECK_THAT(seen.end->message(), Catch::Contains("does not match"));
  }
  SECTION("a broken WAV file, before anything is sent") {
    const FestivalSpeech& speech = festival("Hello from a pipe.", "kal");
    const fs::path cut = work_dir() / "cut.wav";
    {
      std::ifstream in(speech.wav, std::ios::binary);
      std::string head(30, '\0');
      in.read(head.data(), 30);
      std::ofstream(cut, std::ios::binary) << head;
    }
    test::PipedProcess cli({AVSPEECH_CLI, "say", "--server", server.address(), "--audio", cut.string()});
    cli.close_input();
    CHECK(cli.wait(10s) == 2);
    CHECK_THAT(cli.err(), Catch::Contains("truncated"));
  }
  // The server still speaks for everyone.
  v1::Request speak;
  speak.mutable_speak()->set_text("Still here.");
  CHECK(control.await_answer(control.send(speak), 5s).has_result());
}

TEST_CASE("the aligner's and the recognizer's data files come from --data-dir, and a broken one stops the start") {
  // A copy of the data directory with one of the two files broken: avspeech render and avspeechd
  // given it must refuse at once, naming the file (before, both read the shipped files whatever
  // --data-dir said, and a broken file failed each utterance that needed it).
  const FestivalSpeech& speech = festival("Data from the directory given.", "kal");
  for (const std::string file : {"speech/phone-recognition.json", "speech/transcript-alignment.json"}) {
    INFO(file);
    const fs::path data = work_dir() / ("data-broken-" + fs::path(file).stem().string());
    fs::remove_all(data);
    fs::copy(AVSPEECH_SOURCE_DATA_DIR, data, fs::copy_options::recursive);
    std::ofstream(data / file) << "{ \"hold_ms\": ";
    const auto render = test::run_command(std::string(AVSPEECH_CLI) + " render --audio " + speech.wav.string() +
                                          " --timeline " + (work_dir() / "broken.json").string() + " --data-dir " +
                                          data.string() + " 2>&1");
    CHECK(render.status != 0);
    CHECK_THAT(render.out, Catch::Contains(fs::path(file).filename().string()));
    const auto daemon = test::run_daemon_briefly("--data-dir " + data.string());
    CHECK(daemon.status != 0);
    CHECK_THAT(daemon.out, Catch::Contains(fs::path(file).filename().string()));
  }
  // The same copy mended renders as the shipped data does.
  const fs::path data = work_dir() / "data-mended";
  fs::remove_all(data);
  fs::copy(AVSPEECH_SOURCE_DATA_DIR, data, fs::copy_options::recursive);
  const auto render = test::run_command(std::string(AVSPEECH_CLI) + " render --audio " + speech.wav.string() +
                                        " --timeline " + (work_dir() / "mended.json").string() + " --data-dir " +
                                        data.string() + " 2>&1");
  INFO(render.out);
  CHECK(render.status == 0);
}
