// Where streamed text is cut into pieces for synthesis (common/speech_engine/stream/piece_cutter.hpp): the
// boundaries found in plain text and SSML, and which cut each situation takes.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include "common/utf8.hpp"
#include "common/speech_engine/stream/piece_cutter.hpp"
#include "common/speech_engine/stream/stream_pace.hpp"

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

// The shipped rules (data/speech/streaming.json), with a shorter piece limit and a few abbreviations.
StreamRules rules() {
  StreamRules r = StreamRules::load(AVSPEECH_SOURCE_DATA_DIR "/speech/streaming.json");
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
  CHECK(cuts("It costs 12. Then").sentence == "It costs 12.");
  CHECK(cuts("Chapter 12. and").sentence.empty());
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
  flowing.unplayed = 2s;
  CHECK(cut_now("First one. Second one. Thi", flowing) == "First one. Second one.");
  CHECK(cut_now("Well, then we", flowing).empty());

  CutSituation low;  // the speech is running out (nothing left to play), but the text keeps coming
  low.idle = 50ms;
  low.text_bytes_per_s = 100;  // fast: the time rules alone decide
  CHECK(cut_now("Well, then we", low).empty());
  low.held = 700ms;  // the listener has waited long enough: take the clause
  CHECK(cut_now("Well, then we", low) == "Well,");
  low.held = 0ms;
  low.idle = 300ms;  // the text stalled: the same
  CHECK(cut_now("Well, then we", low) == "Well,");
  CHECK(cut_now("no punctuation at al", low).empty());
  low.idle = 800ms;  // stalled longer: whole words
  CHECK(cut_now("no punctuation at al", low) == "no punctuation at");
  low.idle = rules().flush_idle;  // and at last everything
  CHECK(cut_now("no punctuation at al", low) == "no punctuation at al");

  CutSituation stalled_but_playing = low;
  stalled_but_playing.unplayed = 2s;  // no hurry while there is sound left
  CHECK(cut_now("no punctuation at al", stalled_but_playing).empty());
}

namespace {

// The start rule with round numbers: speech at 15 bytes a second; over a 10 s horizon,
// text at 12 bytes a second falls behind by 2 s, and 15 bytes (1 s) must be left to cut,
// plus 150 ms to synthesize them: 3.15 s, 47.25 bytes, must be buffered. The start rule
// alone: no phrase rule.
StreamRules start_rules() {
  StreamRules r = rules();
  r.phrase_bytes = 0;
  r.low_water = 150ms;
  r.next_cut_bytes = 15;
  r.cover_horizon = 10s;
  r.text_rate_margin = 0;
  r.cover_hold = 3000ms;
  r.stopped_intervals = 3;
  return r;
}

CutSituation text_at(double bytes_per_s) {
  CutSituation s;
  s.speech_bytes_per_s = 15;
  s.text_bytes_per_s = bytes_per_s;
  s.fragment_interval = 250ms;
  s.idle = 100ms;
  return s;
}

}  // namespace

TEST_CASE("the start rule: what is buffered must last the horizon, the text's rate counted") {
  const StreamRules r = start_rules();
  CHECK(speech_covers_next_cut(30, text_at(15), r));  // text as fast as speech: no hold
  CHECK_FALSE(speech_covers_next_cut(30, text_at(12), r));  // 2 s buffered
  CHECK_FALSE(speech_covers_next_cut(47, text_at(12), r));
  CHECK(speech_covers_next_cut(48, text_at(12), r));  // 3.2 s
  // Audio still to play counts: 1.2 s + 2 s against 3.15 s.
  CutSituation playing = text_at(12);
  playing.unplayed = 1200ms;
  CHECK(speech_covers_next_cut(30, playing, r));
  playing.unplayed = 1100ms;
  CHECK_FALSE(speech_covers_next_cut(30, playing, r));
  // Slower text needs more: at 9 bytes a second, 4 s + 1.15 s.
  CHECK_FALSE(speech_covers_next_cut(77, text_at(9), r));
  CHECK(speech_covers_next_cut(78, text_at(9), r));
  // The margin takes the text's rate lower: 15 counts as 12.
  StreamRules margin = r;
  margin.text_rate_margin = 0.2;
  CHECK_FALSE(speech_covers_next_cut(30, text_at(15), margin));
  CHECK(speech_covers_next_cut(48, text_at(15), margin));
  // A faster voice falls further behind the same text: 2.5 s + 0.75 s + 0.15 s.
  CutSituation fast_voice = text_at(15);
  fast_voice.speech_bytes_per_s = 20;
  CHECK_FALSE(speech_covers_next_cut(67, fast_voice, r));
  CHECK(speech_covers_next_cut(68, fast_voice, r));
  // No rate yet (one fragment), text that has stopped coming, or no start rule: no hold.
  CutSituation unknown = text_at(12);
  unknown.text_bytes_per_s.reset();
  CHECK(speech_covers_next_cut(30, unknown, r));
  CutSituation stopped = text_at(12);
  stopped.idle = 750ms;  // three of its 250 ms intervals
  CHECK(speech_covers_next_cut(30, stopped, r));
  stopped.idle = 740ms;
  CHECK_FALSE(speech_covers_next_cut(30, stopped, r));
  StreamRules off = r;
  off.next_cut_bytes = 0;
  CHECK(speech_covers_next_cut(30, text_at(1), off));
  // As much as one piece may hold goes on whatever the rate.
  CHECK(speech_covers_next_cut(r.max_piece_bytes, text_at(0.1), r));
}

TEST_CASE("slow text holds the first sentence until the buffer covers the horizon, or for the longest hold") {
  const StreamRules r = start_rules();
  const std::string sentence = "This sentence is thirty bytes.";
  REQUIRE(sentence.size() == 30);
  const auto cut = [&](std::string_view text, const CutSituation& s) {
    return std::string(text.substr(0, choose_cut(text, s, r, false)));
  };
  CHECK(cut(sentence, text_at(15)) == sentence);  // text as fast as speech: at once
  CutSituation slow = text_at(12);
  CHECK(cut(sentence, slow).empty());
  CHECK(cut(sentence + " And then some more", slow) == sentence);  // 49 bytes buffered
  slow.held = 3000ms;
  CHECK(cut(sentence, slow) == sentence);  // waited as long as the rule may make it
  CutSituation playing = text_at(12);
  playing.unplayed = 500ms;  // over the low water mark: sentences go as they come
  CHECK(cut(sentence, playing) == sentence);
  CutSituation closed = text_at(1);
  closed.closed = true;
  CHECK(cut(sentence, closed) == sentence);
}

TEST_CASE("once speaking, a stream running low takes a clause or a word at once, if it covers the next cut") {
  const StreamRules r = start_rules();
  const auto cut = [&](std::string_view text, const CutSituation& s) {
    return std::string(text.substr(0, choose_cut(text, s, r, false)));
  };
  const std::string text = "Well, this goes on and on and on and on and on";  // a clause, then words
  CutSituation first = text_at(30);
  first.idle = 50ms;  // the text flows: before the first piece, a clause waits for the time rules
  CHECK(cut(text, first).empty());
  CutSituation later = first;
  later.started = true;
  later.unplayed = 100ms;
  CHECK(cut(text, later) == "Well,");
  CHECK(cut("no punctuation at al", later) == "no punctuation at");
  later.text_bytes_per_s = 1;  // the text comes far slower than speech: build it up first
  CHECK(cut(text, later).empty());
  CHECK(cut("no punctuation at al", later).empty());
  StreamRules off = r;  // the policy before the start rule: later pieces wait as the first
  off.next_cut_bytes = 0;
  CutSituation old = first;
  old.started = true;
  CHECK(choose_cut(text, old, off, false) == 0);
}

TEST_CASE("a first piece less than a sentence waits for a second fragment, which says the text's rate") {
  const StreamRules r = start_rules();
  CutSituation one_fragment;  // no rate yet
  one_fragment.held = 700ms;
  one_fragment.idle = 300ms;  // "Sure," then the next word 0.35 s later
  CHECK(choose_cut("Sure, here", one_fragment, r, false) == 0);
  CHECK(choose_cut("Hi there. Then", one_fragment, r, false) == 9);  // a sentence goes at once
  one_fragment.idle = r.word_idle;  // the text has stalled: the time rules decide
  CHECK(choose_cut("Sure, here", one_fragment, r, false) == 5);
}

namespace {

// The phrase rule with round numbers (speech at 15 bytes a second, no margin): a phrase is
// expected 30 bytes on from the last phrase end, at least 15 bytes more; before the first
// piece, a long one of 60.
StreamRules phrase_rules() {
  StreamRules r = start_rules();
  r.phrase_bytes = 30;
  r.long_phrase_bytes = 60;
  r.phrase_rate_margin = 0;
  return r;
}

CutSituation speaking_at(double bytes_per_s) {
  CutSituation s = text_at(bytes_per_s);
  s.started = true;
  return s;
}

// Speaking, and running low.
CutSituation low_at(double bytes_per_s) {
  CutSituation s = text_at(bytes_per_s);
  s.started = true;
  s.unplayed = 100ms;
  return s;
}

}  // namespace

TEST_CASE("the phrase rule applies to text no faster than speech") {
  const StreamRules r = phrase_rules();
  CHECK(speaks_phrases(text_at(12), r));
  CHECK(speaks_phrases(text_at(15), r));  // as fast as the speech: it cannot build up
  CHECK_FALSE(speaks_phrases(text_at(15.5), r));
  StreamRules margin = r;
  margin.phrase_rate_margin = 0.2;  // 18 counts as 14.4
  CHECK(speaks_phrases(text_at(18), margin));
  CHECK_FALSE(speaks_phrases(text_at(19), margin));
  CutSituation unknown = text_at(1);
  unknown.text_bytes_per_s.reset();  // one fragment says nothing of a rate
  CHECK_FALSE(speaks_phrases(unknown, r));
  StreamRules off = r;
  off.phrase_bytes = 0;
  CHECK_FALSE(speaks_phrases(text_at(1), off));
}

TEST_CASE("a phrase goes once its speech lasts until the next phrase end is expected") {
  const StreamRules r = phrase_rules();
  // Nothing of the next phrase here: 30 bytes at 12 a second, 2.5 s, and 150 ms to synthesize.
  CHECK_FALSE(speech_covers_next_phrase(39, 0, speaking_at(12), r));
  CHECK(speech_covers_next_phrase(40, 0, speaking_at(12), r));
  // 10 bytes of it here: 20 to come, 1.67 s + 0.15 s, 27.25 bytes of speech.
  CHECK_FALSE(speech_covers_next_phrase(27, 10, speaking_at(12), r));
  CHECK(speech_covers_next_phrase(28, 10, speaking_at(12), r));
  // Longer than a phrase already: at least 15 bytes more are expected (1.4 s).
  CHECK_FALSE(speech_covers_next_phrase(20, 50, speaking_at(12), r));
  CHECK(speech_covers_next_phrase(22, 50, speaking_at(12), r));
  // Audio still to play counts: 1 s + 25 bytes (1.67 s) against 2.65 s.
  CutSituation playing = speaking_at(12);
  playing.unplayed = 1000ms;
  CHECK_FALSE(speech_covers_next_phrase(24, 0, playing, r));
  CHECK(speech_covers_next_phrase(25, 0, playing, r));
  // Slower text needs more: at 6 bytes a second, 5 s + 0.15 s.
  CHECK_FALSE(speech_covers_next_phrase(77, 0, speaking_at(6), r));
  CHECK(speech_covers_next_phrase(78, 0, speaking_at(6), r));
  // Text that has stopped (three of its 250 ms intervals) is not waited for.
  CutSituation stopped = speaking_at(12);
  stopped.idle = 750ms;
  CHECK(speech_covers_next_phrase(5, 0, stopped, r));
  // A mean interval made short by a token sent in two does not make slow text's gap a stop:
  // the text must be idle for word_idle too.
  CutSituation split = speaking_at(12);
  split.fragment_interval = 10ms;
  split.idle = r.word_idle - 10ms;
  CHECK_FALSE(speech_covers_next_phrase(5, 0, split, r));
  split.idle = r.word_idle;
  CHECK(speech_covers_next_phrase(5, 0, split, r));
  // Before the first piece, a long phrase: 60 bytes at 12 a second, 5 s + 0.15 s.
  CHECK_FALSE(speech_covers_next_phrase(77, 0, text_at(12), r));
  CHECK(speech_covers_next_phrase(78, 0, text_at(12), r));
}

TEST_CASE("text slower than speech is spoken in whole phrases, a bare word only once the text has stopped") {
  const StreamRules r = phrase_rules();
  const auto cut = [&](std::string_view text, const CutSituation& s, const StreamRules& rules) {
    return std::string(text.substr(0, choose_cut(text, s, rules, false)));
  };
  // The last phrase end here, a clause after a sentence too: 38 bytes cover 20 to come.
  const std::string two = "We have a sentence here. And a clause, then some";
  CHECK(cut(two, low_at(12), r) == "We have a sentence here. And a clause,");
  // "Well," alone (0.33 s) does not last until the next phrase end (1.3 s more): it waits,
  // at the comma, for the speech's longest hold.
  const std::string well = "Well, this goes on and on and on";
  CHECK(cut(well, low_at(12), r).empty());
  CutSituation held = low_at(12);
  held.held = r.cover_hold;
  CHECK(cut(well, held, r) == "Well,");
  // No phrase end: the words wait, past the time rules' holds, while the text still comes.
  const std::string words = "no punctuation at al";
  CutSituation waiting = low_at(12);
  waiting.held = std::max(r.word_hold, r.cover_hold) + 1s;
  waiting.idle = 300ms;
  CHECK(cut(words, waiting, r).empty());
  waiting.idle = std::max(r.word_idle, 740ms);  // not yet three of its 250 ms intervals
  CHECK(cut(words, waiting, r).empty());
  waiting.idle = std::max(r.word_idle, 750ms);  // the text has stopped: a bare word goes
  CHECK(cut(words, waiting, r) == "no punctuation at");
  // Before the first piece too, once the lag covers a long phrase: 72 bytes (4.8 s) against
  // 53 to come (4.42 s + 0.15 s); 31 bytes do not.
  CutSituation first = text_at(12);
  CHECK(cut("Sure, here is", first, r).empty());
  CHECK(cut("Sure, here is a short overview. The museum", first, r).empty());
  CHECK(cut("Sure, here is a short overview. The museum opens at nine in the morning, and it", first, r) ==
        "Sure, here is a short overview. The museum opens at nine in the morning,");
  // Text faster than speech: the start rule, a word at once.
  CHECK(cut(words, low_at(30), r) == "no punctuation at");
  // The start rule alone (the policy before the phrase rule) cut the bare word of slow text,
  // and the speech then waited between two words.
  StreamRules off = r;
  off.phrase_bytes = 0;
  CHECK(cut(words, waiting, off) == "no punctuation at");
  waiting.idle = 300ms;
  CHECK(cut(words, waiting, off) == "no punctuation at");
}

TEST_CASE("the pace over a window follows text that speeds up") {
  using Clock = StreamPace::Clock;
  StreamPace pace(15, 2s);
  const Clock::time_point t0{};
  pace.arrived(10, t0);
  pace.arrived(10, t0 + 1s);
  CHECK(*pace.text_bytes_per_s(t0 + 1s) == Approx(10));  // younger than the window: its whole history
  pace.arrived(10, t0 + 2s);
  pace.arrived(40, t0 + 3s);
  pace.arrived(40, t0 + 4s);
  CHECK(*pace.text_bytes_per_s(t0 + 4s) == Approx(40));  // the last 2 s: 80 bytes (since the first: 22.5)
  CHECK(*pace.text_bytes_per_s(t0 + 5s) == Approx(20));  // and as it stalls
  CHECK(*pace.text_bytes_per_s(t0 + 7s) == Approx(0));
  // A flood of tiny fragments is kept in a bounded window and still counted whole.
  StreamPace flood(15, 2s);
  for (int i = 0; i <= 100000; ++i) flood.arrived(1, t0 + std::chrono::microseconds(40 * i));
  CHECK(*flood.text_bytes_per_s(t0 + 4s) == Approx(50000.0 / 2).epsilon(0.03));
  StreamPace whole(15);
  whole.arrived(10, t0);
  whole.arrived(10, t0 + 1s);
  whole.arrived(10, t0 + 2s);
  whole.arrived(40, t0 + 3s);
  whole.arrived(40, t0 + 4s);
  CHECK(*whole.text_bytes_per_s(t0 + 4s) == Approx(25));
}

TEST_CASE("the pace: the text's rate from its fragments, the speech's from its pieces") {
  using Clock = StreamPace::Clock;
  StreamPace pace(15);
  const Clock::time_point t0{};
  pace.arrived(0, t0);  // an OpenStream without text is no fragment
  pace.arrived(40, t0 + 1s);  // the first fragment says nothing of a rate
  CHECK_FALSE(pace.text_bytes_per_s(t0 + 2s));
  CHECK_FALSE(pace.fragment_interval());
  pace.arrived(10, t0 + 2s);
  pace.arrived(10, t0 + 3s);
  CHECK(*pace.text_bytes_per_s(t0 + 3s) == Approx(10));
  CHECK(*pace.text_bytes_per_s(t0 + 5s) == Approx(5));  // a stall lowers it
  CHECK(*pace.fragment_interval() == 1s);
  CHECK(pace.speech_bytes_per_s() == 15);  // the prior until a second of speech says otherwise
  pace.spoken(10, 500ms);
  CHECK(pace.speech_bytes_per_s() == 15);
  pace.spoken(30, 1500ms);
  CHECK(pace.speech_bytes_per_s() == Approx(20));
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
