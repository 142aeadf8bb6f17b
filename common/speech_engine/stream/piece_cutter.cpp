#include "common/speech_engine/stream/piece_cutter.hpp"

#include <algorithm>
#include <array>
#include <cctype>

#include "common/utf8.hpp"
#include "common/ascii.hpp"

namespace avspeech {
namespace {

bool is_one_of(std::string_view cp, std::initializer_list<std::string_view> set) {
  return std::find(set.begin(), set.end(), cp) != set.end();
}
// Ends a sentence only when whitespace (or nothing yet) follows: "3.14", "e.g.x".
bool is_spaced_sentence_end(std::string_view cp) { return is_one_of(cp, {".", "!", "?", "\u2026"}); }
// Ends a sentence whatever follows (CJK and Arabic punctuation).
bool is_tight_sentence_end(std::string_view cp) { return is_one_of(cp, {"\u3002", "\uFF01", "\uFF1F", "\u061F"}); }
bool is_spaced_clause_end(std::string_view cp) { return is_one_of(cp, {",", ";", ":", "\u2014", "\u2013"}); }
bool is_tight_clause_end(std::string_view cp) { return is_one_of(cp, {"\uFF0C", "\uFF1B", "\uFF1A", "\u3001"}); }
bool is_closer(std::string_view cp) {
  return is_one_of(cp, {"\"", "'", ")", "]", "\u201D", "\u2019", "\u00BB", "\u300D", "\u300F"});
}
bool is_space(std::string_view cp) {
  return cp == " " || cp == "\n" || cp == "\t" || cp == "\r" || cp == "\u00A0" || cp == "\u3000";
}
bool is_ascii_letter(std::string_view cp) { return cp.size() == 1 && std::isalpha(static_cast<unsigned char>(cp[0])); }
bool is_ascii_digit(std::string_view cp) { return cp.size() == 1 && std::isdigit(static_cast<unsigned char>(cp[0])); }
bool is_letter(std::string_view cp) { return is_ascii_letter(cp) || (cp.size() > 1 && !is_space(cp)); }

// Follows SSML markup through the text: whether a position is inside a tag, an entity or an
// element (other than <speak>), where no cut may fall.
class MarkupState {
 public:
  explicit MarkupState(bool ssml) : ssml_(ssml) {}
  // Takes code point `cp` (the text from `rest` on follows it) and says whether it belongs to markup.
  bool take(std::string_view cp, std::string_view rest) {
    if (!ssml_) return false;
    if (in_tag_) {
      if (quote_ != '\0') {
        if (cp.size() == 1 && cp[0] == quote_) quote_ = '\0';
      } else if (cp == "\"" || cp == "'") {
        quote_ = cp[0];
      } else if (cp == ">") {
        in_tag_ = false;
        if (!closing_ && !self_closing_ && counts_) ++depth_;
        if (closing_ && counts_ && depth_ > 0) --depth_;
      } else {
        self_closing_ = cp == "/";
      }
      return true;
    }
    if (in_entity_) {
      in_entity_ = cp != ";";
      return true;
    }
    if (cp == "<") {
      in_tag_ = true;
      closing_ = rest.starts_with("/");
      self_closing_ = false;
      const std::string_view name = closing_ ? rest.substr(1) : rest;
      // <speak> wraps the whole stream; <?xml ...?> and <!-- --> open nothing.
      counts_ = !name.starts_with("speak") && !name.starts_with("?") && !name.starts_with("!");
      return true;
    }
    if (cp == "&") {
      in_entity_ = true;
      return true;
    }
    return false;
  }
  bool outside() const { return !in_tag_ && !in_entity_ && depth_ == 0; }

 private:
  bool ssml_;
  bool in_tag_ = false, in_entity_ = false, closing_ = false, self_closing_ = false, counts_ = false;
  char quote_ = '\0';
  int depth_ = 0;
};


// Whether the period at code point `period` ends its sentence, by the word before it (letters
// and inner periods: "e.g"). `spaced`: whitespace follows it.
bool period_ends_sentence(const std::vector<std::string_view>& cps, std::size_t period, bool spaced,
                          const std::vector<std::string>& abbreviations) {
  std::size_t begin = period;
  while (begin > 0 && (is_letter(cps[begin - 1]) || (cps[begin - 1] == "." && begin >= 2 && is_letter(cps[begin - 2]))))
    --begin;
  // After a number: "It costs 12. Then" ends there, but "3." as the last to arrive may be "3.14".
  if (begin == period) return period == 0 || !is_ascii_digit(cps[period - 1]) || spaced;
  if (period - begin == 1) return false;  // an initial: "J. Smith"
  std::string word;
  for (std::size_t i = begin; i < period; ++i) word += cps[i];
  word = ascii_lowercase(word);
  return std::find(abbreviations.begin(), abbreviations.end(), word) == abbreviations.end();
}

}  // namespace

Boundaries find_boundaries(std::string_view text, bool ssml, const std::vector<std::string>& abbreviations) {
  const std::vector<std::string_view> cps = utf8::code_points(text);
  std::vector<std::size_t> offset(cps.size() + 1, 0);
  for (std::size_t i = 0; i < cps.size(); ++i) offset[i + 1] = offset[i] + cps[i].size();

  Boundaries found;
  MarkupState markup(ssml);
  const auto after_closers = [&](std::size_t i) {
    while (i < cps.size() && (is_closer(cps[i]) || is_spaced_sentence_end(cps[i]))) ++i;
    return i;
  };
  const auto first_letter_after = [&](std::size_t i) {
    while (i < cps.size() && is_space(cps[i])) ++i;
    return i < cps.size() ? cps[i] : std::string_view{};
  };
  for (std::size_t i = 0; i < cps.size(); ++i) {
    const std::string_view cp = cps[i];
    const bool was_outside = markup.outside();
    if (markup.take(cp, text.substr(offset[i + 1])) || !was_outside) continue;
    if (is_tight_sentence_end(cp) || is_tight_clause_end(cp)) {
      const std::size_t end = after_closers(i + 1);
      found.clause = found.word = offset[end];
      if (is_tight_sentence_end(cp)) found.sentence = offset[end];
      i = end - 1;
      continue;
    }
    if (is_spaced_sentence_end(cp)) {
      const std::size_t end = after_closers(i + 1);
      const bool at_end = end == cps.size();
      if (!at_end && !is_space(cps[end])) {
        i = end - 1;
        continue;
      }
      // "etc. and": a lower-case word after the period goes on with the sentence.
      const std::string_view next = first_letter_after(end);
      const bool goes_on = is_ascii_letter(next) && std::islower(static_cast<unsigned char>(next[0]));
      const bool period = cp == ".";
      if (!goes_on && (!period || period_ends_sentence(cps, i, !at_end, abbreviations))) {
        found.sentence = found.clause = found.word = offset[end];
      } else if (!at_end) {
        found.word = offset[end];
      }
      i = end - 1;
      continue;
    }
    if (is_spaced_clause_end(cp)) {
      const std::size_t end = after_closers(i + 1);
      const bool spaced = end < cps.size() && is_space(cps[end]);
      // At the very end, a comma after a word is a clause end ("1,000" has a digit before it).
      const bool trailing = end == cps.size() && i > 0 && is_letter(cps[i - 1]);
      if (spaced || trailing) found.clause = found.word = offset[end];
      i = end - 1;
      continue;
    }
    if (is_space(cp) && i > 0 && !is_space(cps[i - 1])) found.word = offset[i];
  }
  found.end_is_safe = markup.outside();
  return found;
}

namespace {

// Idle for `floor` and for stopped_intervals of its mean interval: the text has stopped coming.
bool text_has_stopped(const CutSituation& situation, const StreamRules& rules, std::chrono::milliseconds floor) {
  return situation.idle >= std::max(floor, situation.fragment_interval * rules.stopped_intervals);
}

}  // namespace

bool speech_covers_next_cut(std::size_t text_bytes, const CutSituation& situation, const StreamRules& rules) {
  if (rules.next_cut_bytes == 0 || !situation.text_bytes_per_s) return true;
  if (text_has_stopped(situation, rules, rules.clause_idle)) return true;
  if (text_bytes >= rules.max_piece_bytes) return true;  // as much as one piece may hold is here
  using Seconds = std::chrono::duration<double>;
  const double speech = situation.speech_bytes_per_s;
  const double text = *situation.text_bytes_per_s * (1.0 - rules.text_rate_margin);
  if (text >= speech) return true;  // the text outruns the speech
  const Seconds buffered = situation.unplayed + Seconds(static_cast<double>(text_bytes) / speech);
  const Seconds needed = Seconds(rules.cover_horizon) * (1.0 - text / speech) +
                         Seconds(static_cast<double>(rules.next_cut_bytes) / speech) + rules.low_water;
  return buffered >= needed;
}

bool speaks_phrases(const CutSituation& situation, const StreamRules& rules) {
  return rules.phrase_bytes > 0 && situation.text_bytes_per_s &&
         *situation.text_bytes_per_s * (1.0 - rules.phrase_rate_margin) <= situation.speech_bytes_per_s;
}

bool speech_covers_next_phrase(std::size_t piece_bytes, std::size_t after_bytes, const CutSituation& situation,
                               const StreamRules& rules) {
  // At least word_idle: a few fragments (a token sent in two, 5 ms apart) can make the mean
  // interval far shorter than slow text's gaps, and releasing a phrase too early makes the
  // wait after it long.
  if (!situation.text_bytes_per_s || text_has_stopped(situation, rules, rules.word_idle)) return true;
  const double text = *situation.text_bytes_per_s * (1.0 - rules.text_rate_margin);
  if (text <= 0) return true;  // nothing comes: holding brings nothing
  using Seconds = std::chrono::duration<double>;
  // Before the first piece, the lag built up must last through a long phrase: text as fast
  // as the speech keeps the lag it had at the start, never more.
  const std::size_t phrase = situation.started ? rules.phrase_bytes : std::max(rules.phrase_bytes, rules.long_phrase_bytes);
  const std::size_t to_come = std::max(phrase > after_bytes ? phrase - after_bytes : 0, rules.next_cut_bytes);
  const Seconds buffered = situation.unplayed + Seconds(static_cast<double>(piece_bytes) / situation.speech_bytes_per_s);
  const Seconds needed = Seconds(static_cast<double>(to_come) / text) + rules.low_water;
  return buffered >= needed;
}

namespace {

// Text slower than speech, running low: the last phrase end here, once its speech lasts
// until the next is expected (or the speech has waited cover_hold). A bare word only once
// the text has stopped: a wait between two words of a phrase is the stall a listener hears
// as a hesitation, a longer pause at a comma or a full stop is not.
std::size_t phrase_cut(std::size_t text_bytes, const Boundaries& b, const CutSituation& situation,
                       const StreamRules& rules) {
  // A sentence end is a clause end too: the last clause end is the last phrase end.
  const std::size_t cut = std::max(b.sentence, b.clause);
  if (cut == 0) return b.word > 0 && text_has_stopped(situation, rules, rules.word_idle) ? b.word : 0;
  if (situation.held >= rules.cover_hold || speech_covers_next_phrase(cut, text_bytes - cut, situation, rules))
    return cut;
  return 0;
}

}  // namespace

std::size_t choose_cut(std::string_view text, const CutSituation& situation, const StreamRules& rules, bool ssml) {
  if (text.empty()) return 0;
  const Boundaries b = find_boundaries(text, ssml, rules.abbreviations);
  if (situation.closed) return text.size();
  const bool running_low = situation.unplayed < rules.low_water;
  // While sound plays, a whole sentence goes at once: more audio queued can only help.
  if (b.sentence > 0 && !running_low) return b.sentence;
  if (b.sentence == 0 && text.size() >= rules.max_piece_bytes) {
    if (b.clause > 0) return b.clause;
    if (b.word > 0) return b.word;
    return b.end_is_safe ? text.size() : 0;
  }
  if (!running_low) return 0;
  if (situation.idle >= rules.flush_idle && b.end_is_safe) return text.size();
  if (speaks_phrases(situation, rules)) return phrase_cut(text.size(), b, situation, rules);
  // The speech needs its next piece: the best boundary the time rules allow. Before the
  // first piece, a clause or a word waits for the time rules (for a sentence end, which
  // eSpeak NG gives its intonation). Later, with the start rule on, it does not: the rule
  // has built up what the speech can say, and waiting now is a stall mid-sentence. (Without
  // the start rule, next_cut_bytes 0, this is the policy before it.)
  const bool going = situation.started && rules.next_cut_bytes > 0;
  std::size_t cut = b.sentence;
  if (cut == 0 && b.clause > 0 &&
      (going || situation.idle >= rules.clause_idle || situation.held >= rules.clause_hold))
    cut = b.clause;
  if (cut == 0 && b.word > 0 && (going || situation.idle >= rules.word_idle || situation.held >= rules.word_hold))
    cut = b.word;
  if (cut == 0) return 0;
  // One fragment says nothing of the text's rate: a first piece less than a sentence waits
  // for a second (at one word every 0.35 s, the clause in a first "Sure," would be spoken
  // alone, then the speech would wait), as long as the text would not count as stalled.
  if (rules.next_cut_bytes > 0 && !situation.started && !situation.text_bytes_per_s && cut != b.sentence &&
      situation.idle < rules.word_idle)
    return 0;
  // Speaking it now must not leave the listener waiting again soon: else wait, a while at
  // most, for the text to build up.
  if (situation.held >= rules.cover_hold || speech_covers_next_cut(text.size(), situation, rules)) return cut;
  return 0;
}

bool is_speakable(std::string_view piece, bool ssml) {
  MarkupState markup(ssml);
  const std::vector<std::string_view> cps = utf8::code_points(piece);
  std::size_t offset = 0;
  for (const std::string_view cp : cps) {
    offset += cp.size();
    if (ssml && cp == "<") return true;  // a mark or a break is worth a call
    if (markup.take(cp, piece.substr(offset))) continue;
    if (is_space(cp) || is_closer(cp) || is_spaced_sentence_end(cp) || is_tight_sentence_end(cp) ||
        is_spaced_clause_end(cp) || is_tight_clause_end(cp))
      continue;
    return true;
  }
  return false;
}

}  // namespace avspeech
