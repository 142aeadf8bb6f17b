// Where streamed text is cut into pieces for synthesis (server/stream/piece_cutter.hpp): the
// boundaries found in plain text and SSML, and which cut each situation takes.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include "common/utf8.hpp"
#include "server/stream/piece_cutter.hpp"

using namespace avspeech;
using namespace std::chrono_literals;

namespace {

const std::vector<std::string> kAbbreviations{"mr", "dr", "e.g", "etc"};

// The text before the last boundary of each kind.
struct Cuts {
  std::string sentence, clause, word;
};
Cuts cuts(std::string_view text, bool ssml = false) {
  const Boundaries b = find_boundaries(text, ssml, kAbbreviations);
  return {std::string(text.substr(0, b.sentence)), std::string(text.substr(0, b.clause)),
          std::string(text.substr(0, b.word))};
}

StreamRules rules() {
  StreamRules r;
  r.abbreviations = kAbbreviations;
  r.max_piece_bytes = 80;
  return r;
}

std::string cut_now(std::string_view text, CutSituation s) {
  return std::string(text.substr(0, choose_cut(text, s, rules(), false)));
}

}  // namespace

TEST_CASE("a sentence ends at its punctuation when whitespace, or nothing yet, follows") {
  CHECK(cuts("Hello there. How are").sentence == "Hello there.");
  CHECK(cuts("Hello there. How are you? Fine").sentence == "Hello there. How are you?");
  CHECK(cuts("Really?! Yes").sentence == "Really?!");
  CHECK(cuts("He said \"stop.\" Then").sentence == "He said \"stop.\"");
  CHECK(cuts("Wait... What").sentence == "Wait...");
  CHECK(cuts("Wait... what").sentence.empty());  // goes on in lower case
  // At the end of what has arrived: the sentence is complete.
  CHECK(cuts("Hello there.").sentence == "Hello there.");
  CHECK(cuts("Is it?").sentence == "Is it?");
}

TEST_CASE("periods that do not end a sentence") {
  CHECK(cuts("It costs 3.14 dollars").sentence.empty());
  CHECK(cuts("Pi is 3.").sentence.empty());  // may be 3.14 still arriving
  CHECK(cuts("Ask Mr. Smith").sentence.empty());
  CHECK(cuts("Ask DR. Smith").sentence.empty());
  CHECK(cuts("J. Smith came").sentence.empty());
  CHECK(cuts("Fruit, e.g. apples").sentence.empty());
  CHECK(cuts("apples, pears etc. and more").sentence.empty());  // goes on in lower case
  CHECK(cuts("see www.example.org now").sentence.empty());
}

TEST_CASE("clauses end at commas, semicolons, colons and dashes followed by a space") {
  CHECK(cuts("Well, then we").clause == "Well,");
  CHECK(cuts("One; two: three").clause == "One; two:");
  CHECK(cuts("It was \u2014 well").clause == "It was \u2014");
  CHECK(cuts("1,000 people").clause.empty());
  CHECK(cuts("So, ").clause == "So,");
  CHECK(cuts("Yes, and so,").clause == "Yes, and so,");  // a comma after a word, last to arrive
  CHECK(cuts("Done. And").clause == "Done.");  // a sentence end ends a clause too
}

TEST_CASE("words end where whitespace follows them") {
  CHECK(cuts("one two thr").word == "one two");
  CHECK(cuts("one two ").word == "one two");
  CHECK(cuts("one").word.empty());
}

TEST_CASE("CJK punctuation ends a sentence or clause with nothing after it") {
  CHECK(cuts("\u4F60\u597D\u3002\u6211").sentence == "\u4F60\u597D\u3002");
  CHECK(cuts("\u4F60\u597D\uFF0C\u6211").clause == "\u4F60\u597D\uFF0C");
}

TEST_CASE("in SSML no cut falls inside markup or inside an element") {
  CHECK(cuts("<speak>Hello. <mark name=\"a.b\"/> World. Ag", true).sentence ==
        "<speak>Hello. <mark name=\"a.b\"/> World.");
  CHECK(cuts("Hi. <prosody rate=\"slow\">Slow. Still slow.</prosody> After", true).sentence == "Hi.");
  CHECK(cuts("Hi. <prosody rate=\"slow\">Slow.</prosody> After. X", true).sentence ==
        "Hi. <prosody rate=\"slow\">Slow.</prosody> After.");
  CHECK(cuts("Fish &amp; chips; peas", true).clause == "Fish &amp; chips;");
  CHECK(cuts("Hello. <break time=", true).sentence == "Hello.");
  CHECK_FALSE(find_boundaries("Hello <break time=", true, {}).end_is_safe);
  CHECK_FALSE(find_boundaries("Hi <emphasis>there", true, {}).end_is_safe);
  CHECK(find_boundaries("Hi <emphasis>there</emphasis>", true, {}).end_is_safe);
  CHECK(find_boundaries("<speak>Hi", true, {}).end_is_safe);
}

TEST_CASE("whole sentences go at once; clauses and words only when the speech would wait") {
  CutSituation flowing;  // text arriving, the speech has plenty left to play
  CHECK(cut_now("First one. Second one. Thi", flowing) == "First one. Second one.");
  CHECK(cut_now("Well, then we", flowing).empty());

  CutSituation low;  // the speech is running out, but the text keeps coming
  low.running_low = true;
  low.idle = 50ms;
  CHECK(cut_now("Well, then we", low).empty());
  low.held = 700ms;  // the listener has waited long enough: take the clause
  CHECK(cut_now("Well, then we", low) == "Well,");
  low.held = 0ms;
  low.idle = 300ms;  // the text stalled: the same
  CHECK(cut_now("Well, then we", low) == "Well,");
  CHECK(cut_now("no punctuation at al", low).empty());
  low.idle = 800ms;  // stalled longer: whole words
  CHECK(cut_now("no punctuation at al", low) == "no punctuation at");
  low.idle = 2000ms;  // and at last everything
  CHECK(cut_now("no punctuation at al", low) == "no punctuation at al");

  CutSituation stalled_but_playing = low;
  stalled_but_playing.running_low = false;  // no hurry while there is sound left
  CHECK(cut_now("no punctuation at al", stalled_but_playing).empty());
}

TEST_CASE("long text without a sentence end is cut at a clause, else a word") {
  const std::string clauses = "this goes on, and on and on and on and on and on and on and on and on and on and on";
  REQUIRE(clauses.size() >= rules().max_piece_bytes);
  CHECK(cut_now(clauses, {}) == "this goes on,");
  const std::string words(90, 'a');
  CHECK(cut_now(words + " b", {}) == words);
}

TEST_CASE("a closed stream's text goes whole") {
  CutSituation closed;
  closed.closed = true;
  CHECK(cut_now("no end", closed) == "no end");
}

TEST_CASE("pieces of only spaces and punctuation have nothing to say") {
  CHECK_FALSE(is_speakable(" ", false));
  CHECK_FALSE(is_speakable(" ...", false));
  CHECK_FALSE(is_speakable("\"?!\" ", false));
  CHECK(is_speakable(" a", false));
  CHECK(is_speakable("\u6211", false));
  CHECK(is_speakable("<break time=\"1s\"/>", true));
}

TEST_CASE("the unfinished character at the end of a text") {
  const std::string text = "a\u00FC\u6771\U0001F600";  // 1, 2, 3 and 4 bytes
  CHECK(utf8::incomplete_tail(text) == 0);
  CHECK(utf8::incomplete_tail(text.substr(0, text.size() - 1)) == 3);
  CHECK(utf8::incomplete_tail(text.substr(0, text.size() - 3)) == 1);
  CHECK(utf8::incomplete_tail(text.substr(0, 2)) == 1);  // the lead byte of ü
  CHECK(utf8::incomplete_tail(text.substr(0, 5)) == 2);  // two bytes of 東
  CHECK(utf8::incomplete_tail("abc") == 0);
}
