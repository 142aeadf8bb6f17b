#include "common/speech_engine/synthesis/timeline_builder.hpp"

#include <cctype>

#include <algorithm>

namespace avspeech {
namespace {

// Moves the leading items that end at or before `end` from `from` to `to`.
template <typename Segment>
void move_closed(std::vector<Segment>& from, std::vector<Segment>& to, SampleIndex end) {
  auto it = std::find_if(from.begin(), from.end(), [&](const Segment& s) { return s.end() > end; });
  std::move(from.begin(), it, std::back_inserter(to));
  from.erase(from.begin(), it);
}

template <typename Point>
void move_points(std::vector<Point>& from, std::vector<Point>& to, SampleIndex end, bool final,
                 SampleIndex Point::*position) {
  auto it = std::find_if(from.begin(), from.end(),
                         [&](const Point& p) { return final ? p.*position > end : p.*position >= end; });
  std::move(from.begin(), it, std::back_inserter(to));
  from.erase(from.begin(), it);
}

// The earliest start among pending segments that straddle `end`: the timeline cannot be
// final past it yet.
template <typename Segment>
SampleIndex limit_by_straddling(const std::vector<Segment>& pending, SampleIndex end) {
  for (const auto& s : pending)
    if (s.start < end && s.end() > end) return s.start;
  return end;
}

bool is_space(std::string_view cp) { return cp == " " || cp == "\t" || cp == "\n" || cp == "\r" || cp == "\u00A0"; }

bool is_sentence_end(std::string_view cp) {
  return cp == "." || cp == "!" || cp == "?" || cp == "\u3002" || cp == "\uFF01" || cp == "\uFF1F" ||
         cp == "\u061F" || cp == "\u037E" || cp == "\u2026";
}

bool is_question_mark(std::string_view cp) {
  return cp == "?" || cp == "\uFF1F" || cp == "\u061F" || cp == "\u037E" || cp == "\u00BF";
}

}  // namespace

TimelineBuilder::TimelineBuilder(const VisemeMapping& mapping, std::string language, std::string_view text,
                                 bool ssml, int sample_rate, std::uint32_t first_phoneme)
    : mapping_(mapping),
      language_(std::move(language)),
      text_index_(text),
      ssml_(ssml),
      min_pause_silence_(ms_to_samples(mapping.boundaries().pause_min_silence_ms, sample_rate)),
      min_pause_sound_(ms_to_samples(mapping.boundaries().pause_min_sound_ms, sample_rate)),
      phoneme_count_(first_phoneme) {}

TimelineChunk TimelineBuilder::add(std::span<const EngineEvent> events, SampleIndex audio_end,
                                   const SynthesizedAudio* audio, SampleIndex release_limit) {
  for (EngineEvent e : events) {
    e.sample = std::clamp(e.sample, std::max(last_sample_, released_), std::max(audio_end, released_));
    last_sample_ = e.sample;
    switch (e.type) {
      case EngineEvent::Type::phoneme: on_phoneme(e, audio); break;
      case EngineEvent::Type::word: on_word(e); break;
      case EngineEvent::Type::sentence: {
        const auto begin = static_cast<std::uint32_t>(std::max(e.text_position - 1, 0));
        pending_.sentences.push_back({begin, e.sample, is_question(begin)});
        break;
      }
      case EngineEvent::Type::mark: pending_.marks.push_back({e.name, e.sample}); break;
      case EngineEvent::Type::clause_end: break;  // sits after the pause it ends; nothing to show
    }
  }
  SampleIndex end = std::min(audio_end, release_limit);
  if (open_phoneme_) end = std::min(end, open_phoneme_->start);
  if (open_word_) end = std::min(end, open_word_->start);
  return take(end, false);
}

void TimelineBuilder::split_open_phoneme(SampleIndex at) {
  if (!open_phoneme_ || at <= open_phoneme_->start) return;
  OpenPhoneme rest = *open_phoneme_;
  close_phoneme(at, rest.mapped.visemes.empty() ? Viseme::sil : rest.mapped.visemes.front());
  rest.closure = std::max<SampleIndex>(0, rest.closure - (at - rest.start));
  rest.start = at;
  open_phoneme_ = std::move(rest);
  last_sample_ = std::max(last_sample_, at);
}

TimelineChunk TimelineBuilder::finish(SampleIndex audio_end) {
  audio_end = std::max({audio_end, last_sample_, released_});
  close_phoneme(audio_end, Viseme::sil);
  close_word(audio_end);
  return take(audio_end, true);
}

void TimelineBuilder::on_phoneme(EngineEvent e, const SynthesizedAudio* audio) {
  if (auto language = VisemeMapping::language_switch(e.name)) {
    language_ = std::move(*language);  // the words that follow use that language's mapping
    return;
  }
  const MappedPhoneme mapped = mapping_.map(e.name, language_);
  if (mapped.kind == MappedPhoneme::Kind::dropped) return;
  const bool pause = mapped.kind == MappedPhoneme::Kind::pause;
  if (pause && open_phoneme_ && open_phoneme_->ipa.empty()) return;  // one pause, however eSpeak splits it
  if (pause && open_phoneme_ && audio) {
    // Keep some of the sounding phoneme (its closure too), and never cross the open word's start.
    SampleIndex floor = open_phoneme_->start + std::max(open_phoneme_->closure, min_pause_sound_);
    if (open_word_) floor = std::max(floor, open_word_->start + min_pause_sound_);
    const SampleIndex silent_from = audio->trailing_silence_start(floor, e.sample);
    if (e.sample - silent_from >= min_pause_silence_) e.sample = silent_from;
  }
  close_phoneme(e.sample, mapped.visemes.empty() ? Viseme::sil : mapped.visemes.front());
  open_phoneme_ = OpenPhoneme{e.name, e.sample, e.closure, mapped};
  if (!open_word_) return;
  if (pause && open_word_->has_phoneme) close_word(e.sample);
  else if (!pause) open_word_->has_phoneme = true;
}

void TimelineBuilder::on_word(const EngineEvent& e) {
  if (e.length <= 0) return;  // eSpeak NG repeats a stale word with length 0
  if (open_word_) take_skipped_words(*open_word_, static_cast<std::uint32_t>(std::max(e.text_position - 1, 0)));
  close_word(e.sample);
  open_word_ = OpenWord{static_cast<std::uint32_t>(std::max(e.text_position - 1, 0)),
                        static_cast<std::uint32_t>(e.length), e.sample, false};
}

// eSpeak NG speaks some function words together with the word before them and reports
// no WORD event for them ("from the kiosk" has events for "from" and "kiosk" only). The
// open word then covers their text too, so that captions show every word of the text:
// "from the" is one word, timed as eSpeak NG spoke it. Not across punctuation or markup.
void TimelineBuilder::take_skipped_words(OpenWord& open, std::uint32_t next_begin) const {
  const std::uint32_t end = open.text_begin + open.text_length;
  if (next_begin <= end || next_begin > text_index_.size()) return;
  const std::string_view gap = text_index_.substr(end, next_begin - end);
  std::size_t last_letter = std::string_view::npos;
  for (std::size_t i = 0; i < gap.size(); ++i) {
    const auto c = static_cast<unsigned char>(gap[i]);
    if (c == '<' || c == '&' || c == '.' || c == ',' || c == ';' || c == ':' || c == '!' || c == '?') return;
    if (std::isalnum(c) || c >= 0x80 || c == '\'' || c == '-') last_letter = i;
  }
  if (last_letter == std::string_view::npos) return;
  // Code points up to and including the last letter of the gap.
  std::uint32_t points = 0;
  for (std::size_t i = 0; i <= last_letter; ++i)
    if ((static_cast<unsigned char>(gap[i]) & 0xC0) != 0x80) ++points;
  open.text_length += points;
}

void TimelineBuilder::close_phoneme(SampleIndex end, Viseme next) {
  if (!open_phoneme_) return;
  OpenPhoneme open = std::move(*open_phoneme_);
  open_phoneme_.reset();
  const MappedPhoneme& mapped = open.mapped;  // as on_phoneme mapped it, in the language then in effect
  if (mapped.kind == MappedPhoneme::Kind::unknown &&
      std::find(unmapped_.begin(), unmapped_.end(), open.ipa) == unmapped_.end())
    unmapped_.push_back(open.ipa);
  if (end <= open.start) return;  // 0 ms phonemes carry nothing visible
  PhonemeSegment segment{std::move(open.ipa), open.start, end - open.start,
                         std::clamp<SampleIndex>(open.closure, 0, end - open.start)};
  for (auto& v : mapping_.stop_segments(segment, phoneme_count_, mapped, next)) pending_.visemes.push_back(v);
  pending_.phonemes.push_back(std::move(segment));
  ++phoneme_count_;
}

void TimelineBuilder::close_word(SampleIndex end) {
  if (!open_word_) return;
  const OpenWord open = *open_word_;
  open_word_.reset();
  if (end <= open.start) return;
  // The words of the text it covers (more than one where eSpeak NG spoke them as one).
  struct Part {
    std::uint32_t begin, length;
    std::size_t sounds;
  };
  const auto as_one_word = [&] {
    pending_.words.push_back({std::string(text_index_.substr(open.text_begin, open.text_length)), open.text_begin,
                              open.text_length, open.start, end - open.start});
  };
  std::vector<Part> parts;
  for (std::uint32_t i = open.text_begin, stop = open.text_begin + open.text_length; i < stop;) {
    while (i < stop && is_space(text_index_.code_point(i))) ++i;
    const std::uint32_t begin = i;
    while (i < stop && !is_space(text_index_.code_point(i))) ++i;
    if (i > begin) parts.push_back({begin, i - begin, 0});
  }
  if (parts.size() < 2) return as_one_word();  // (nearly every word)
  // Its sounding phonemes' starts: each word of the text starts at one, the sounds shared
  // out by the words' spellings ("We shall": w iː | ʃ æ l).
  std::vector<SampleIndex> starts;
  for (const auto& p : pending_.phonemes)
    if (!p.is_pause() && p.start >= open.start && p.start < end) starts.push_back(p.start);
  if (open_phoneme_ && open_phoneme_->mapped.kind != MappedPhoneme::Kind::pause && open_phoneme_->start >= open.start &&
      open_phoneme_->start < end)
    starts.push_back(open_phoneme_->start);
  if (starts.size() < parts.size()) return as_one_word();
  for (auto& part : parts) part.sounds = mapping_.sounds_in_spelling(text_index_.substr(part.begin, part.length), language_);
  // Word k starts at phoneme first[k]: its rounded share of them, at least one per word.
  std::size_t total = 0;
  for (const auto& p : parts) total += p.sounds;
  const std::size_t n = parts.size(), m = starts.size();
  std::vector<std::size_t> first(n, 0);
  std::size_t before = 0;
  for (std::size_t k = 1; k < n; ++k) {
    before += parts[k - 1].sounds;
    const std::size_t share = (2 * before * m + total) / (2 * total);
    first[k] = std::clamp(share, first[k - 1] + 1, m - (n - k));
  }
  for (std::size_t k = 0; k < n; ++k) {
    const SampleIndex from = k == 0 ? open.start : starts[first[k]];
    const SampleIndex to = k + 1 == n ? end : starts[first[k + 1]];
    pending_.words.push_back({std::string(text_index_.substr(parts[k].begin, parts[k].length)), parts[k].begin,
                              parts[k].length, from, to - from});
  }
}

bool TimelineBuilder::is_question(std::uint32_t text_begin) const {
  bool in_markup = false;
  for (std::size_t i = text_begin; i < text_index_.size(); ++i) {
    const std::string_view cp = text_index_.code_point(i);
    if (ssml_ && cp == "<") in_markup = true;
    if (in_markup) {
      in_markup = cp != ">";
      continue;
    }
    if (cp == "\u00BF") return true;  // Spanish opening question mark
    if (is_sentence_end(cp)) return is_question_mark(cp);
  }
  return false;
}

TimelineChunk TimelineBuilder::take(SampleIndex end, bool final) {
  end = std::max(end, released_);
  for (SampleIndex previous = -1; previous != end;) {
    previous = end;
    end = limit_by_straddling(pending_.phonemes, end);
    end = limit_by_straddling(pending_.words, end);
  }
  TimelineChunk chunk;
  chunk.begin = released_;
  chunk.end = end;
  chunk.final = final;
  move_closed(pending_.phonemes, chunk.phonemes, end);
  move_closed(pending_.visemes, chunk.visemes, end);
  move_closed(pending_.words, chunk.words, end);
  move_points(pending_.sentences, chunk.sentences, end, final, &SentenceStart::start);
  move_points(pending_.marks, chunk.marks, end, final, &Mark::position);
  released_ = end;
  return chunk;
}

}  // namespace avspeech
