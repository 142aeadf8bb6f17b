#include "common/viseme_mapping.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "avspeech/v1/data.pb.h"
#include "common/proto_json.hpp"
#include "common/ascii.hpp"

namespace avspeech {
namespace {

std::vector<Viseme> parse_visemes(const v1::PhonemeVisemes& entry) {
  if (entry.visemes_size() < 1 || entry.visemes_size() > 2)
    throw std::runtime_error("viseme mapping: \"" + entry.ipa() + "\" must list one or two visemes");
  std::vector<Viseme> out;
  for (const auto& name : entry.visemes()) {
    auto v = viseme_from_name(name);
    if (!v) throw std::runtime_error("viseme mapping: \"" + entry.ipa() + "\" names unknown viseme \"" + name + "\"");
    out.push_back(*v);
  }
  return out;
}

template <typename Entries>
void fill(std::unordered_map<std::string, std::vector<Viseme>>& table, const Entries& entries, std::size_t& longest) {
  for (const auto& entry : entries) {
    if (entry.ipa().empty()) throw std::runtime_error("viseme mapping: an entry has an empty ipa");
    if (!table.emplace(entry.ipa(), parse_visemes(entry)).second)
      throw std::runtime_error("viseme mapping: \"" + entry.ipa() + "\" is listed twice");
    longest = std::max(longest, entry.ipa().size());
  }
}

bool language_matches(std::string_view prefix, std::string_view language) {
  return language.substr(0, prefix.size()) == prefix &&
         (language.size() == prefix.size() || language[prefix.size()] == '-');
}

// eSpeak NG announces a switch of language inside an utterance as a phoneme "(xx)".
bool is_language_switch(std::string_view ipa) {
  return ipa.size() >= 3 && ipa.front() == '(' && ipa.back() == ')';
}

// Adjacent repeats are one shape; more than two shapes keep the first and the last
// (the onset and the target of the movement).
std::vector<Viseme> simplify(std::vector<Viseme> visemes) {
  visemes.erase(std::unique(visemes.begin(), visemes.end()), visemes.end());
  if (visemes.size() > 2) visemes = {visemes.front(), visemes.back()};
  return visemes;
}

}  // namespace

VisemeMapping VisemeMapping::load(const std::filesystem::path& file) {
  v1::VisemeMapping message;
  load_json_message(file, message);
  return from_message(message);
}

VisemeMapping VisemeMapping::from_message(const v1::VisemeMapping& message) {
  VisemeMapping m;
  fill(m.general_, message.phonemes(), m.longest_key_);
  for (const auto& language : message.languages()) {
    Table table;
    fill(table, language.phonemes(), m.longest_key_);
    m.languages_.emplace_back(language.language(), std::move(table));
  }
  std::stable_sort(m.languages_.begin(), m.languages_.end(),
                   [](const auto& a, const auto& b) { return a.first.size() > b.first.size(); });
  for (const auto& d : message.spelling_digraphs()) {
    std::vector<std::string> groups(d.digraphs().begin(), d.digraphs().end());
    std::stable_sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
    m.digraphs_.emplace_back(d.language(), std::move(groups));
  }
  m.strip_.assign(message.strip().begin(), message.strip().end());
  m.ignore_.assign(message.ignore().begin(), message.ignore().end());
  m.first_share_ = message.first_share();
  if (!(m.first_share_ > 0.0 && m.first_share_ < 1.0))
    throw std::runtime_error("viseme mapping: firstShare must be given, between 0 and 1");
  const auto& rules = message.boundaries();
  const auto positive = [](double value, const char* name) {
    if (!(value > 0 && std::isfinite(value)))
      throw std::runtime_error(std::string("viseme mapping: boundaries.") + name + " must be given, above 0");
    return value;
  };
  m.boundaries_.pause_min_silence_ms = positive(rules.pause_min_silence_ms(), "pauseMinSilenceMs");
  m.boundaries_.pause_min_sound_ms = positive(rules.pause_min_sound_ms(), "pauseMinSoundMs");
  m.boundaries_.rise_window_ms = positive(rules.rise_window_ms(), "riseWindowMs");
  m.boundaries_.rise_margin_db = positive(rules.rise_margin_db(), "riseMarginDb");
  m.boundaries_.bilabial_min_closure_ms = positive(rules.bilabial_min_closure_ms(), "bilabialMinClosureMs");
  m.boundaries_.approach_margin_db = positive(rules.approach_margin_db(), "approachMarginDb");
  m.boundaries_.liquid_min_ms = positive(rules.liquid_min_ms(), "liquidMinMs");
  if (m.boundaries_.bilabial_min_closure_ms > 1000)
    throw std::runtime_error("viseme mapping: boundaries.bilabialMinClosureMs must not exceed 1000");
  if (message.fallback().empty()) throw std::runtime_error("viseme mapping: fallback must be given");
  const auto fallback = viseme_from_name(message.fallback());
  if (!fallback) throw std::runtime_error("viseme mapping: unknown fallback viseme \"" + message.fallback() + "\"");
  m.fallback_ = {*fallback};
  return m;
}

const VisemeMapping::Table* VisemeMapping::language_table(std::string_view language) const {
  for (const auto& [code, table] : languages_)
    if (language_matches(code, language)) return &table;
  return nullptr;
}

const std::vector<Viseme>* VisemeMapping::find(const Table* language_table, const std::string& symbol) const {
  if (language_table) {
    if (auto it = language_table->find(symbol); it != language_table->end()) return &it->second;
  }
  if (auto it = general_.find(symbol); it != general_.end()) return &it->second;
  return nullptr;
}

std::string VisemeMapping::strip_modifiers(std::string_view ipa) const {
  std::string out(ipa);
  for (const auto& mark : strip_) {
    for (auto pos = out.find(mark); pos != std::string::npos; pos = out.find(mark, pos)) out.erase(pos, mark.size());
  }
  return out;
}

bool VisemeMapping::decompose(const Table* table, std::string_view symbol, std::vector<Viseme>& out) const {
  std::size_t i = 0;
  while (i < symbol.size()) {
    std::size_t matched = 0;
    for (std::size_t n = std::min(longest_key_, symbol.size() - i); n > 0 && matched == 0; --n) {
      if (const auto* visemes = find(table, std::string(symbol.substr(i, n)))) {
        out.insert(out.end(), visemes->begin(), visemes->end());
        matched = n;
      }
    }
    if (matched == 0) return false;
    i += matched;
  }
  return !out.empty();
}

std::optional<std::string> VisemeMapping::language_switch(std::string_view ipa) {
  if (!is_language_switch(ipa)) return std::nullopt;
  return std::string(ipa.substr(1, ipa.size() - 2));
}

MappedPhoneme VisemeMapping::map(std::string_view ipa, std::string_view language) const {
  using Kind = MappedPhoneme::Kind;
  if (ipa.empty()) return {Kind::pause, {Viseme::sil}};
  if (is_language_switch(ipa) || std::find(ignore_.begin(), ignore_.end(), ipa) != ignore_.end())
    return {Kind::dropped, {}};

  const Table* table = language_table(language);
  if (const auto* visemes = find(table, std::string(ipa))) return {Kind::mapped, *visemes};
  const std::string base = strip_modifiers(ipa);
  if (base.empty()) return {Kind::dropped, {}};  // a lone modifier, such as a separate ʲ event
  if (const auto* visemes = find(table, base)) return {Kind::mapped, *visemes};
  std::vector<Viseme> parts;
  if (decompose(table, base, parts)) return {Kind::mapped, simplify(std::move(parts))};
  return {Kind::unknown, fallback_};
}

std::vector<VisemeSegment> VisemeMapping::segments(const PhonemeSegment& phoneme, std::uint32_t index,
                                                   const MappedPhoneme& mapped) const {
  if (mapped.visemes.empty()) return {};
  if (mapped.visemes.size() == 1 || phoneme.duration < 2)
    return {{mapped.visemes.front(), phoneme.start, phoneme.duration, index}};
  SampleIndex first = std::llround(static_cast<double>(phoneme.duration) * first_share_);
  first = std::clamp<SampleIndex>(first, 1, phoneme.duration - 1);
  return {{mapped.visemes[0], phoneme.start, first, index},
          {mapped.visemes[1], phoneme.start + first, phoneme.duration - first, index}};
}

}  // namespace avspeech

namespace avspeech {

std::vector<VisemeSegment> VisemeMapping::stop_segments(const PhonemeSegment& phoneme, std::uint32_t index,
                                                        const MappedPhoneme& mapped, Viseme next) const {
  if (mapped.visemes.empty()) return {};
  const SampleIndex closure = std::clamp<SampleIndex>(phoneme.closure, 0, phoneme.duration);
  if (closure <= 0) return segments(phoneme, index, mapped);
  const Viseme shut = mapped.visemes.front();
  Viseme released = mapped.visemes.back();
  if (mapped.visemes.size() == 1 && released == Viseme::PP) released = next;
  std::vector<VisemeSegment> out{{shut, phoneme.start, closure, index}};
  if (closure < phoneme.duration) out.push_back({released, phoneme.start + closure, phoneme.duration - closure, index});
  return out;
}

std::size_t VisemeMapping::sounds_in_spelling(std::string_view word, std::string_view language) const {
  const std::vector<std::string>* groups = nullptr;
  for (const auto& [prefix, list] : digraphs_)
    if (language_matches(prefix, language)) groups = &list;
  const std::string lower = ascii_lowercase(word);
  std::size_t sounds = 0;
  for (std::size_t i = 0; i < lower.size();) {
    const auto c = static_cast<unsigned char>(lower[i]);
    if ((c & 0xC0) == 0x80 || !(std::isalnum(c) || c >= 0x80)) {  // continuation bytes, apostrophes, hyphens
      ++i;
      continue;
    }
    std::size_t step = 1;
    if (groups)
      for (const auto& g : *groups)
        if (lower.compare(i, g.size(), g) == 0) {
          step = g.size();
          break;
        }
    ++sounds;
    i += step;
  }
  return std::max<std::size_t>(sounds, 1);
}

}  // namespace avspeech
