// Streamed speech from the Python client against a real avspeechd over TCP: the library's
// speak_stream (an iterable of str or bytes) and speak_stream_async (an async iterable, the
// event loop never blocked), and its command line's `say --stream` fed by a slow pipe.
// ctest-labels: python
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "tests/support/piped_process.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace {

using namespace std::chrono_literals;
using avspeech::test::PipedProcess;
using avspeech::test::ServerProcess;
namespace fs = std::filesystem;

constexpr const char* kPython = "/usr/bin/python3";

// Streams argv[5] as one utterance in the way argv[4] says, and prints what came of it.
constexpr const char* kProgram = R"(import asyncio, sys, time
sys.path.insert(0, sys.argv[1])
import avspeech_client as av
av.load_protocol(sys.argv[2])
port, mode, text = int(sys.argv[3]), sys.argv[4], sys.argv[5]
control = av.Connection("127.0.0.1", port, name="control")
control.hello(av.pb.ROLE_CONTROL, "stream test")
kinds = []
options = dict(words=True, on_event=lambda e: kinds.append(av.pb.UtteranceEvent.Kind.Name(e.kind)))

def every_byte():  # a chat tool's pace, each character cut in pieces
    for b in text.encode():
        time.sleep(0.01)
        yield bytes([b])

def every_character():
    for c in text:
        time.sleep(0.01)
        yield c

async def every_byte_async():
    for b in text.encode():
        await asyncio.sleep(0.01)
        yield bytes([b])

async def ticking(streaming):  # the event loop must stay free while it streams and waits
    ticks = 0
    async def tick():
        nonlocal ticks
        while True:
            await asyncio.sleep(0.01)
            ticks += 1
    ticker = asyncio.ensure_future(tick())
    began = time.monotonic()
    spoken = await streaming
    ticker.cancel()
    print("ticks %d of %d" % (ticks, (time.monotonic() - began) / 0.01))
    return spoken

if mode == "bytes":
    spoken = control.speak_stream(every_byte(), **options)
elif mode == "str":
    spoken = control.speak_stream(every_character(), **options)
elif mode == "async":
    spoken = asyncio.run(ticking(control.speak_stream_async(every_byte_async(), **options)))
elif mode == "async-list":
    spoken = asyncio.run(ticking(control.speak_stream_async([text[i:i + 3] for i in range(0, len(text), 3)], **options)))
elif mode == "whole":  # behind another utterance: nothing of it is taken before that one ends
    control.ask(av.pb.Request(speak=av.pb.Speak(text="A sentence before the stream, which waits behind it.")))
    spoken = control.speak_stream([text], rate=449, **options)
print("kinds", " ".join(k for k in kinds if k != "WORD"))
print("words", "|".join(e.word for e in spoken.events if e.kind == av.pb.UtteranceEvent.WORD))
print("received %d retries %d ending %s" % (spoken.state.received_bytes, spoken.retries,
                                            av.pb.UtteranceEvent.Kind.Name(spoken.ending.kind)))
)";

struct Outcome {
  int status = -1;
  std::string out, err;
};

Outcome stream_with_library(const ServerProcess& server, const std::string& mode, const std::string& text) {
  const fs::path program = fs::temp_directory_path() / ("avspeech-stream-" + std::to_string(getpid()) + ".py");
  std::ofstream(program) << kProgram;
  PipedProcess python({kPython, program.string(), AVSPEECH_PYTHON_DIR, AVSPEECH_PYTHON_GENERATED,
                       std::to_string(server.port()), mode, text});
  python.close_input();
  Outcome o;
  o.status = python.wait(120s);
  o.out = python.out();
  o.err = python.err();
  fs::remove(program);
  return o;
}

std::string joined(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : "|") + w;
  return out;
}

std::string line_after(const std::string& out, const std::string& key) {
  std::smatch m;
  return std::regex_search(out, m, std::regex("(^|\n)" + key + " ([^\n]*)")) ? m[2].str() : "";
}

// Streams `text` in the way `mode` says and checks that it was heard as one utterance with
// the text's words; returns what the program printed.
std::string streamed(const ServerProcess& server, const std::string& mode, const std::string& text) {
  const Outcome o = stream_with_library(server, mode, text);
  INFO("mode " << mode << "\nstdout:\n" << o.out << "\nstderr:\n" << o.err << "\nserver log:\n" << server.log());
  REQUIRE(o.status == 0);
  CHECK(line_after(o.out, "kinds") == "STARTED FINISHED");
  CHECK(line_after(o.out, "words") == joined(avspeech::test::words_rendered(AVSPEECH_CLI, text)));
  CHECK(line_after(o.out, "received").rfind(std::to_string(text.size()) + " ", 0) == 0);
  CHECK(o.out.find("ending FINISHED") != std::string::npos);
  return o.out;
}

}  // namespace

TEST_CASE("the Python library streams an iterable of fragments as one utterance") {
  ServerProcess server;
  for (const std::string mode : {"bytes", "str"}) streamed(server, mode, avspeech::test::kMultiByteText);
}

TEST_CASE("the Python library streams an async iterable without blocking the event loop") {
  ServerProcess server;
  for (const std::string mode : {"async", "async-list"}) {
    const std::string out = streamed(server, mode, avspeech::test::kMultiByteText);
    // A blocked loop would have ticked far less than once every 10 ms while the speech played.
    std::smatch m;
    const std::string ticks = line_after(out, "ticks");
    INFO("ticks " << ticks);
    REQUIRE(std::regex_search(ticks, m, std::regex(R"((\d+) of (\d+))")));
    CHECK(std::stoi(m[1]) * 2 >= std::stoi(m[2]));
  }
}

TEST_CASE("the Python library sends a fragment again while the stream's buffer is full; nothing is lost") {
  // 1 KiB of unspoken text at most, and a stream queued behind another utterance: the 1.3 KB
  // text, one fragment (sent in 1 KiB pieces), cannot all go in at once.
  ServerProcess server({"--stream-buffer-kb", "1"});
  const std::string out = streamed(server, "whole", avspeech::test::kParagraph);
  std::smatch m;
  REQUIRE(std::regex_search(out, m, std::regex(R"(retries (\d+))")));
  CHECK(std::stoi(m[1]) > 0);
}

TEST_CASE("avspeech_cli.py say --stream speaks a pipe written one byte at a time") {
  ServerProcess server;
  const std::string text = avspeech::test::kMultiByteText;
  PipedProcess say({kPython, std::string(AVSPEECH_PYTHON_DIR) + "/avspeech_cli.py", "--generated",
                    AVSPEECH_PYTHON_GENERATED, "--server", server.address(), "say", "--stream", "--words"});
  REQUIRE(say.trickle(text, 1, 15ms));
  say.close_input();
  const int status = say.wait(60s);
  const std::string out = say.out();
  INFO("stdout:\n" << out << "\nstderr:\n" << say.err() << "\nserver log:\n" << server.log());
  REQUIRE(status == 0);
  CHECK(avspeech::test::lines_with(out, "\"event\":\"accepted\"").size() == 1);
  CHECK(avspeech::test::lines_with(out, "\"event\":\"started\"").size() == 1);
  CHECK(avspeech::test::lines_with(out, "\"event\":\"finished\"").size() == 1);
  std::vector<std::string> words;
  const std::regex word("\"word\":\"([^\"]*)\"");
  for (const auto& line : avspeech::test::lines_with(out, "\"event\":\"word\"")) {
    std::smatch m;
    if (std::regex_search(line, m, word)) words.push_back(m[1]);
  }
  CHECK(words == avspeech::test::words_rendered(AVSPEECH_CLI, text));
  const auto closed = avspeech::test::lines_with(out, "\"event\":\"closed\"");
  REQUIRE(closed.size() == 1);
  CHECK(closed[0].find("\"received_bytes\":" + std::to_string(text.size())) != std::string::npos);
}
