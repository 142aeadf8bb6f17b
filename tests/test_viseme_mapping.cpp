// The IPA -> viseme mapping as shipped in data/visemes/espeak-ipa.json: pauses, language
// switches, diphthong splits, modifier stripping, language overrides, unknown symbols.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <set>
#include <utility>
#include <stdexcept>
#include <string>
#include <vector>

#include "avspeech/v1/data.pb.h"
#include "common/proto_json.hpp"
#include "common/viseme_mapping.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using Kind = MappedPhoneme::Kind;

namespace {

const std::string kFile = std::string(AVSPEECH_SOURCE_DATA_DIR) + "/visemes/espeak-ipa.json";

std::vector<Viseme> visemes(const std::string& ipa, const std::string& language = "en-us") {
  return test::shipped_mapping().map(ipa, language).visemes;
}

Kind kind(const std::string& ipa, const std::string& language = "en-us") {
  return test::shipped_mapping().map(ipa, language).kind;
}

v1::VisemeMapping shipped_message() {
  v1::VisemeMapping message;
  load_json_message(kFile, message);
  return message;
}

}  // namespace

TEST_CASE("the empty phoneme is a pause shown as sil") {
  const MappedPhoneme m = test::shipped_mapping().map("", "en-us");
  CHECK(m.kind == Kind::pause);
  CHECK(m.visemes == std::vector<Viseme>{Viseme::sil});
}

TEST_CASE("a language switch such as (en) has no sound and is dropped") {
  for (const char* sw : {"(en)", "(ja)", "(en-us)"}) {
    INFO(sw);
    const MappedPhoneme m = test::shipped_mapping().map(sw, "ru");
    CHECK(m.kind == Kind::dropped);
    CHECK(m.visemes.empty());
  }
}

TEST_CASE("a diphthong gives two visemes, split 60/40 by segments()") {
  const VisemeMapping& mapping = test::shipped_mapping();
  const MappedPhoneme m = mapping.map("aɪ", "en-us");
  REQUIRE(m.kind == Kind::mapped);
  REQUIRE(m.visemes == std::vector<Viseme>{Viseme::aa, Viseme::ih});
  CHECK(mapping.first_share() == Approx(0.6));

  const PhonemeSegment phoneme{"aɪ", 1000, 2205};  // 100 ms at 22050 Hz
  const auto segments = mapping.segments(phoneme, 7, m);
  REQUIRE(segments.size() == 2);
  CHECK(segments[0].viseme == Viseme::aa);
  CHECK(segments[0].start == 1000);
  CHECK(segments[0].duration == 1323);  // round(2205 * 0.6)
  CHECK(segments[1].viseme == Viseme::ih);
  CHECK(segments[1].start == 2323);
  CHECK(segments[1].duration == 882);
  CHECK(segments[0].phoneme == 7);
  CHECK(segments[1].phoneme == 7);
  CHECK(segments[1].end() == phoneme.end());
}

TEST_CASE("segments() of very short and single-viseme phonemes") {
  const VisemeMapping& mapping = test::shipped_mapping();
  const MappedPhoneme ai = mapping.map("aɪ", "en-us");

  const auto two = mapping.segments({"aɪ", 10, 2}, 0, ai);  // each viseme keeps one sample
  REQUIRE(two.size() == 2);
  CHECK(two[0].duration == 1);
  CHECK(two[1].start == 11);
  CHECK(two[1].duration == 1);

  const auto one = mapping.segments({"aɪ", 10, 1}, 0, ai);  // no room to split
  REQUIRE(one.size() == 1);
  CHECK(one[0].viseme == Viseme::aa);
  CHECK(one[0].duration == 1);

  const auto t = mapping.segments({"t", 50, 300}, 3, mapping.map("t", "en-us"));
  REQUIRE(t.size() == 1);
  CHECK(t[0].viseme == Viseme::DD);
  CHECK(t[0].start == 50);
  CHECK(t[0].duration == 300);

  CHECK(mapping.segments({"(en)", 0, 100}, 0, mapping.map("(en)", "en-us")).empty());
}

TEST_CASE("modifiers are stripped to the base symbol") {
  CHECK(kind("tʰ") == Kind::mapped);
  CHECK(visemes("tʰ") == std::vector<Viseme>{Viseme::DD});
  CHECK(visemes("iː") == std::vector<Viseme>{Viseme::ih});
  CHECK(visemes("pʲ", "ru") == std::vector<Viseme>{Viseme::PP});
  CHECK(visemes("ɑ̃", "fr-fr") == std::vector<Viseme>{Viseme::aa});  // nasalised
  CHECK(visemes("t͡s", "lv") == std::vector<Viseme>{Viseme::DD, Viseme::SS});  // tie bar
  CHECK(visemes("k`", "am") == std::vector<Viseme>{Viseme::kk});  // eSpeak's ejective/retroflex mark
  CHECK(visemes("ʔe", "da") == std::vector<Viseme>{Viseme::E});  // stød: no glottal shape of its own
  CHECK(visemes("ʔ", "ar") == std::vector<Viseme>{Viseme::kk});  // the lone symbol is an entry
  CHECK(kind("ʲ", "ru") == Kind::dropped);                      // a lone modifier
}

TEST_CASE("multi-symbol units split into known symbols, keeping the first and last shape") {
  CHECK(visemes("ai", "fi") == std::vector<Viseme>{Viseme::aa, Viseme::ih});
  CHECK(visemes("iou", "cmn") == std::vector<Viseme>{Viseme::ih, Viseme::ou});
  CHECK(visemes("ss", "it") == std::vector<Viseme>{Viseme::SS});  // repeats are one shape
  // Aspiration written as h is not a separate kk.
  CHECK(visemes("ph", "cmn") == std::vector<Viseme>{Viseme::PP});
  CHECK(visemes("th", "cmn") == std::vector<Viseme>{Viseme::DD});
}

TEST_CASE("language entries override the general table for that language only") {
  CHECK(visemes("y", "ru") == std::vector<Viseme>{Viseme::ih});     // eSpeak's ы
  CHECK(visemes("y", "ru-lv") == std::vector<Viseme>{Viseme::ih});  // a prefix of the code matches
  CHECK(visemes("y", "de") == std::vector<Viseme>{Viseme::ou});     // the rounded vowel elsewhere
  CHECK(visemes("y", "fr-fr") == std::vector<Viseme>{Viseme::ou});
  CHECK(visemes("y", "rue") == std::vector<Viseme>{Viseme::ou});    // "ru" is not a prefix of "rue"
  CHECK(visemes("yː", "ru") == std::vector<Viseme>{Viseme::ih});    // stripping keeps the override

  CHECK(visemes("ɜː", "en-us") == std::vector<Viseme>{Viseme::RR});  // r-coloured nurse vowel
  CHECK(visemes("ɜː", "en-gb") == std::vector<Viseme>{Viseme::E});
  CHECK(visemes("c", "hi") == std::vector<Viseme>{Viseme::CH});  // Hindi च is an affricate
  CHECK(visemes("c", "tr") == std::vector<Viseme>{Viseme::kk});  // Turkish k before front vowels
}

TEST_CASE("an unknown symbol is reported as unknown and shown with the fallback") {
  const MappedPhoneme m = test::shipped_mapping().map("ʭ", "en-us");
  CHECK(m.kind == Kind::unknown);
  CHECK(m.visemes == std::vector<Viseme>{Viseme::E});
  CHECK(shipped_message().fallback() == "E");
  CHECK(kind("tʭ") == Kind::unknown);  // a split must cover the whole symbol
}

TEST_CASE("the shipped file is valid: every viseme name parses, no entry is listed twice") {
  REQUIRE_NOTHROW(VisemeMapping::load(kFile));
  const v1::VisemeMapping message = shipped_message();
  CHECK(message.phonemes_size() > 100);

  const auto check_entries = [](const auto& entries, const std::string& where) {
    std::set<std::string> seen;
    for (const auto& entry : entries) {
      INFO(where << " \"" << entry.ipa() << "\"");
      CHECK_FALSE(entry.ipa().empty());
      CHECK(seen.insert(entry.ipa()).second);
      CHECK(entry.visemes_size() >= 1);
      CHECK(entry.visemes_size() <= 2);
      for (const auto& name : entry.visemes()) {
        INFO("viseme " << name);
        CHECK(viseme_from_name(name).has_value());
      }
    }
  };
  check_entries(message.phonemes(), "phonemes");
  for (const auto& language : message.languages()) {
    CHECK_FALSE(language.language().empty());
    check_entries(language.phonemes(), "language " + language.language());
  }
  CHECK(viseme_from_name(message.fallback()).has_value());

  // And the loader itself rejects what this test checks.
  v1::VisemeMapping bad = message;
  bad.mutable_phonemes(0)->set_visemes(0, "XX");
  CHECK_THROWS_AS(VisemeMapping::from_message(bad), std::runtime_error);
  bad = message;
  *bad.add_phonemes() = message.phonemes(0);
  CHECK_THROWS_AS(VisemeMapping::from_message(bad), std::runtime_error);
  bad = message;
  bad.mutable_phonemes(0)->add_visemes("aa");
  bad.mutable_phonemes(0)->add_visemes("aa");
  CHECK_THROWS_AS(VisemeMapping::from_message(bad), std::runtime_error);

  // The data file is the one home of the split, the fallback and the boundary rules: a file
  // that leaves one out is refused, nothing fills it in.
  bad = message;
  bad.clear_first_share();
  CHECK_THROWS_WITH(VisemeMapping::from_message(bad), Catch::Contains("firstShare must be given"));
  bad = message;
  bad.clear_fallback();
  CHECK_THROWS_WITH(VisemeMapping::from_message(bad), Catch::Contains("fallback must be given"));
  using Clear = void (v1::BoundaryRules::*)();
  const std::pair<std::string, Clear> rules[] = {{"pauseMinSilenceMs", &v1::BoundaryRules::clear_pause_min_silence_ms},
                                                 {"pauseMinSoundMs", &v1::BoundaryRules::clear_pause_min_sound_ms},
                                                 {"riseWindowMs", &v1::BoundaryRules::clear_rise_window_ms},
                                                 {"riseMarginDb", &v1::BoundaryRules::clear_rise_margin_db},
                                                 {"bilabialMinClosureMs", &v1::BoundaryRules::clear_bilabial_min_closure_ms},
                                                 {"approachMarginDb", &v1::BoundaryRules::clear_approach_margin_db},
                                                 {"liquidMinMs", &v1::BoundaryRules::clear_liquid_min_ms}};
  for (const auto& [name, clear] : rules) {
    INFO(name);
    bad = message;
    (bad.mutable_boundaries()->*clear)();
    CHECK_THROWS_WITH(VisemeMapping::from_message(bad), Catch::Contains("boundaries." + name + " must be given"));
  }
}
