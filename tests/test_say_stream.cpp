// `avspeech say --stream` against a real avspeechd over TCP: standard input, written the way
// a chat tool writes it (a few bytes, a pause), is spoken as one utterance as it arrives.
// ctest-labels: cli
#include <catch2/catch.hpp>

#include <chrono>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/util/json_util.h>

#include "avspeech/v1/protocol.pb.h"
#include "tests/support/piped_process.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/test_support.hpp"

namespace {

using namespace std::chrono_literals;
using avspeech::test::PipedProcess;
using avspeech::test::ServerProcess;
namespace v1 = avspeech::v1;

// What `say --stream --words` printed: one Envelope a line, in the protocol's JSON.
struct Said {
  std::vector<v1::Envelope> messages;
  std::uint64_t utterance = 0;  // from the OpenStream answer

  explicit Said(const std::string& out) {
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      v1::Envelope e;
      if (!google::protobuf::util::JsonStringToMessage(line, &e).ok()) FAIL("not an Envelope: " << line);
      if (e.has_result() && e.result().has_stream()) utterance = e.result().stream().utterance();
      messages.push_back(e);
    }
  }
  int count(v1::UtteranceEvent::Kind kind) const {
    int n = 0;
    for (const auto& e : messages) n += e.has_utterance_event() && e.utterance_event().kind() == kind;
    return n;
  }
  std::vector<std::string> words() const {
    std::vector<std::string> out;
    for (const auto& e : messages)
      if (e.has_utterance_event() && e.utterance_event().kind() == v1::UtteranceEvent::WORD)
        out.push_back(e.utterance_event().word());
    return out;
  }
  // The CloseStream answer: how much of the input the server took.
  std::uint64_t received_bytes() const {
    for (const auto& e : messages)
      if (e.has_result() && e.result().has_appended() && e.result().appended().closed())
        return e.result().appended().received_bytes();
    return 0;
  }
  bool only_ours() const {
    for (const auto& e : messages)
      if (e.has_utterance_event() && e.utterance_event().utterance() != utterance) return false;
    return true;
  }
};

std::vector<std::string> say_stream(const ServerProcess& server, std::vector<std::string> extra = {}) {
  std::vector<std::string> argv = {AVSPEECH_CLI, "say", "--stream", "--words", "--server", server.address()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

}  // namespace

TEST_CASE("say --stream speaks a text written one byte at a time, split inside its characters, as one utterance") {
  ServerProcess server;
  const std::string text = avspeech::test::kMultiByteText;
  PipedProcess say(say_stream(server));
  REQUIRE(say.trickle(text, 1, 15ms));  // every UTF-8 character arrives in pieces
  say.close_input();
  const int status = say.wait(60s);
  INFO("stdout:\n" << say.out() << "\nstderr:\n" << say.err() << "\nserver log:\n" << server.log());
  REQUIRE(status == 0);
  const Said said(say.out());
  REQUIRE(said.utterance != 0);
  CHECK(said.only_ours());
  CHECK(said.count(v1::UtteranceEvent::STARTED) == 1);
  CHECK(said.count(v1::UtteranceEvent::FINISHED) == 1);
  CHECK(said.count(v1::UtteranceEvent::CANCELLED) == 0);
  CHECK(said.received_bytes() == text.size());
  CHECK(said.words() == avspeech::test::words_rendered(AVSPEECH_CLI, text));
}

TEST_CASE("say --stream: stopped while the text still comes, it says so and exits 1") {
  ServerProcess server;
  PipedProcess say(say_stream(server));
  REQUIRE(say.write("This sentence is spoken while more text is still on its way. "));
  std::this_thread::sleep_for(1500ms);  // it is being heard
  const auto stop = avspeech::test::run_command(std::string(AVSPEECH_CLI) + " stop --server " + server.address());
  CHECK(stop.status == 0);
  say.trickle("And this never is", 3, 20ms);  // appends to the ended stream are refused
  say.close_input();
  const int status = say.wait(30s);
  INFO("stdout:\n" << say.out() << "\nstderr:\n" << say.err());
  CHECK(status == 1);
  CHECK(say.err().find("cancelled") != std::string::npos);
  const Said said(say.out());
  CHECK(said.count(v1::UtteranceEvent::CANCELLED) == 1);
  CHECK(said.count(v1::UtteranceEvent::FINISHED) == 0);
}

TEST_CASE("say --stream: a stream the server ended for want of text fails only if text came after") {
  ServerProcess server({"--stream-idle-ms", "300"});
  SECTION("more text: exit 1, saying that the rest was not spoken") {
    PipedProcess say(say_stream(server));
    REQUIRE(say.write("Hello there."));
    std::this_thread::sleep_for(2500ms);  // ended after 300 ms without text, and heard
    say.write(" And this comes too late.");
    say.close_input();
    const int status = say.wait(30s);
    INFO("stdout:\n" << say.out() << "\nstderr:\n" << say.err());
    CHECK(status == 1);
    CHECK(say.err().find("the rest was not spoken") != std::string::npos);
    CHECK(Said(say.out()).count(v1::UtteranceEvent::FINISHED) == 1);
  }
  SECTION("no more text: all of it was heard, exit 0") {
    PipedProcess say(say_stream(server));
    REQUIRE(say.write("Hello there."));
    std::this_thread::sleep_for(2500ms);
    say.close_input();
    CHECK(say.wait(30s) == 0);
  }
}

TEST_CASE("say --stream: a server whose stream buffer is full makes it wait and send again; nothing is lost") {
  // 1 KiB of unspoken text at most, and nothing of the stream is taken while it waits in the
  // queue behind another utterance: the 1.3 KB text, written at once, cannot all go in.
  ServerProcess server({"--stream-buffer-kb", "1"});
  // (Long enough, about 7 s, to be still playing when a sanitized say has started and sent
  // its text on a loaded machine: a clean-clone CI run once found it over first.)
  const auto before = avspeech::test::run_command(std::string(AVSPEECH_CLI) + " say 'A sentence before the stream, " +
                                                  "which waits behind it for as long as this sentence takes to say, " +
                                                  "and then a little while longer, until it ends.' --server " +
                                                  server.address());
  REQUIRE(before.status == 0);
  const std::string text = avspeech::test::kParagraph;
  PipedProcess say(say_stream(server, {"--rate", "449"}));
  REQUIRE(say.write(text));
  say.close_input();
  const int status = say.wait(120s);
  INFO("stdout:\n" << say.out() << "\nstderr:\n" << say.err() << "\nserver log:\n" << server.log());
  REQUIRE(status == 0);
  CHECK(say.err().find("holds as much unspoken text as it takes") != std::string::npos);  // it did wait
  const Said said(say.out());
  CHECK(said.only_ours());
  CHECK(said.count(v1::UtteranceEvent::STARTED) == 1);
  CHECK(said.count(v1::UtteranceEvent::FINISHED) == 1);
  CHECK(said.received_bytes() == text.size());
  CHECK(said.words() == avspeech::test::words_rendered(AVSPEECH_CLI, text));
}
