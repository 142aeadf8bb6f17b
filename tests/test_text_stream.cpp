// A streamed utterance's text buffer (common/speech_engine/stream/text_stream.hpp): fragments split
// anywhere, the limits, and pieces handed to the engine's thread as the rules allow.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <thread>

#include "common/speech_engine/stream/text_stream.hpp"

using namespace avspeech;
using namespace std::chrono_literals;

namespace {

StreamRules quick_rules() {
  StreamRules r = StreamRules::load(AVSPEECH_SOURCE_DATA_DIR "/speech/streaming.json");
  r.clause_idle = 40ms;
  r.clause_hold = 80ms;
  r.word_idle = 120ms;
  r.word_hold = 200ms;
  r.flush_idle = 200ms;
  return r;
}

const std::atomic<bool> kNotCancelled{false};
TextStream::Clock::duration always_low() { return {}; }  // nothing left to play

std::string speak_all(TextStream& s) {
  std::string spoken;
  while (auto piece = s.next_piece(kNotCancelled, always_low)) spoken += piece->text;
  return spoken;
}

}  // namespace

TEST_CASE("fragments may split a character at any byte") {
  const std::string text = "Gr\u00FC\u00DFe aus \u6771\u4EAC! \U0001F600 Ok.";
  TextStream s(quick_rules(), {}, false);
  for (char byte : text) REQUIRE_FALSE(s.append(std::string_view(&byte, 1)));
  CHECK(s.state().received_bytes == text.size());
  CHECK(s.close() == 0);
  CHECK(speak_all(s) == text);
}

TEST_CASE("an invalid fragment is refused whole and the stream goes on") {
  TextStream s(quick_rules(), {}, false);
  REQUIRE_FALSE(s.append("ok \xC3"));  // the first byte of ü
  const auto bad = s.append("\x28");  // not a continuation byte
  REQUIRE(bad);
  CHECK(bad->kind == StreamRefusal::Kind::invalid_text);
  REQUIRE_FALSE(s.append("\xBC!"));  // the rest of ü
  const auto nul = s.append(std::string("a\0b", 3));
  REQUIRE(nul);
  CHECK(nul->kind == StreamRefusal::Kind::invalid_text);
  CHECK(s.append("\xFF")->kind == StreamRefusal::Kind::invalid_text);
  s.close();
  CHECK(speak_all(s) == "ok \u00FC!");
}

TEST_CASE("limits: unspoken text, the whole text, a closed stream") {
  TextStream s(quick_rules(), {10, 25}, false);
  REQUIRE_FALSE(s.append("Hi there. "));
  const auto full = s.append("xy");
  REQUIRE(full);
  CHECK(full->kind == StreamRefusal::Kind::buffer_full);
  CHECK(s.state().unspoken_bytes == 10);
  // Speaking some makes room: the refused fragment can be sent again.
  REQUIRE(s.next_piece(kNotCancelled, always_low)->text == "Hi there.");
  CHECK_FALSE(s.append("xy"));
  CHECK(s.state().unspoken_bytes == 3);
  s.close();
  CHECK(s.append("x")->kind == StreamRefusal::Kind::not_open);

  TextStream big(quick_rules(), {10, 100}, false);
  CHECK(big.append("12345678901")->kind == StreamRefusal::Kind::too_large);  // could never fit

  TextStream t(quick_rules(), {100, 12}, false);
  REQUIRE_FALSE(t.append("0123456789"));
  CHECK(t.append("abc")->kind == StreamRefusal::Kind::too_long);
}

TEST_CASE("closing inside a character drops its bytes and says how many") {
  TextStream s(quick_rules(), {}, false);
  REQUIRE_FALSE(s.append("Hi \xE6\x9D"));  // two of the three bytes of 東
  CHECK(s.close() == 2);
  CHECK(speak_all(s) == "Hi ");
}

TEST_CASE("a sentence goes at once; a clause only once the text has stalled") {
  TextStream s(quick_rules(), {}, false);
  REQUIRE_FALSE(s.append("First sentence. Then, more"));
  const auto t0 = std::chrono::steady_clock::now();
  auto piece = s.next_piece(kNotCancelled, always_low);
  REQUIRE(piece);
  CHECK(piece->text == "First sentence.");
  CHECK(piece->first_code_point == 0);
  CHECK_FALSE(piece->last);
  // (That it came at once, without waiting for any time rule, is choose_cut's: tested there.)
  piece = s.next_piece(kNotCancelled, always_low);  // waits for the clause rule
  REQUIRE(piece);
  CHECK(piece->text == " Then,");
  CHECK(piece->first_code_point == 15);
  CHECK(std::chrono::steady_clock::now() - t0 >= 40ms);
  s.close();
  piece = s.next_piece(kNotCancelled, always_low);
  REQUIRE(piece);
  CHECK(piece->text == " more");
  CHECK(piece->last);
  CHECK_FALSE(s.next_piece(kNotCancelled, always_low));
}

TEST_CASE("a waiting engine wakes for a fragment, and for a cancel") {
  TextStream s(quick_rules(), {}, false);
  std::thread writer([&] {
    std::this_thread::sleep_for(20ms);
    (void)s.append("Hello there. ");
  });
  const auto piece = s.next_piece(kNotCancelled, always_low);
  writer.join();
  REQUIRE(piece);
  CHECK(piece->text == "Hello there.");

  std::atomic<bool> cancelled{false};
  std::thread canceller([&] {
    std::this_thread::sleep_for(20ms);
    cancelled = true;
  });
  CHECK_FALSE(s.next_piece(cancelled, always_low));
  canceller.join();
}

TEST_CASE("pieces of only spaces and punctuation are skipped, their text counted") {
  TextStream s(quick_rules(), {}, false);
  REQUIRE_FALSE(s.append("One. "));
  auto piece = s.next_piece(kNotCancelled, always_low);
  REQUIRE(piece);
  CHECK(piece->text == "One.");
  REQUIRE_FALSE(s.append("... "));  // a sentence end, and nothing to say in it
  std::thread writer([&] {
    std::this_thread::sleep_for(50ms);
    (void)s.append("Two.");
    s.close();
  });
  piece = s.next_piece(kNotCancelled, always_low);
  writer.join();
  REQUIRE(piece);
  CHECK(piece->text == " Two.");
  CHECK(piece->first_code_point == 8);
  // (Whether it is the last depends on whether the close came before it was taken.)
  if (!piece->last) CHECK_FALSE(s.next_piece(kNotCancelled, always_low));
}

TEST_CASE("an ended stream refuses fragments") {
  TextStream s(quick_rules(), {}, false);
  s.end();
  CHECK(s.append("late")->kind == StreamRefusal::Kind::not_open);
  CHECK(s.state().over);
}
