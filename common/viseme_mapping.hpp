#pragma once
// IPA -> viseme mapping, loaded from a data file (data/visemes/espeak-ipa.json).
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "common/timeline.hpp"
#include "common/viseme.hpp"

namespace avspeech {
namespace v1 { class VisemeMapping; }

struct MappedPhoneme {
  enum class Kind {
    pause,    // the empty phoneme: silence
    mapped,   // found in the table, directly or after stripping modifiers / splitting
    dropped,  // a pseudo-phoneme with no sound of its own, such as a language switch "(en)"
    unknown,  // not mappable: `visemes` holds the fallback
  };
  Kind kind = Kind::unknown;
  std::vector<Viseme> visemes;  // one or two
};

// BoundaryRules from the data file, in ms and dB (proto/avspeech/v1/data.proto explains each;
// the data file gives every value, so none is written here).
struct BoundaryTunables {
  double pause_min_silence_ms = 0;
  double pause_min_sound_ms = 0;
  double rise_window_ms = 0;
  double rise_margin_db = 0;
  double bilabial_min_closure_ms = 0;
  double approach_margin_db = 0;
  double liquid_min_ms = 0;
};

class VisemeMapping {
 public:
  static VisemeMapping load(const std::filesystem::path& file);
  static VisemeMapping from_message(const v1::VisemeMapping& message);

  // eSpeak NG announces a switch of language inside an utterance as a phoneme "(xx)"
  // (and the switch back as "(yy)"): the language switched to, or nullopt.
  static std::optional<std::string> language_switch(std::string_view ipa);

  // `language` is the voice's language code ("en-us", "ru"); language-specific entries win.
  MappedPhoneme map(std::string_view ipa, std::string_view language) const;

  // The viseme segments of one phoneme: the two-viseme split gives the first viseme
  // `first_share` of the duration (at least one sample each when the phoneme allows it).
  std::vector<VisemeSegment> segments(const PhonemeSegment& phoneme, std::uint32_t phoneme_index,
                                      const MappedPhoneme& mapped) const;

  // How many sounds the spelling of `word` suggests in `language`: its letters, a digraph of
  // the language ("th", "ee") counting as one; at least 1. For sharing out the sounds of
  // words eSpeak NG speaks as one.
  std::size_t sounds_in_spelling(std::string_view word, std::string_view language) const;

  double first_share() const { return first_share_; }
  const BoundaryTunables& boundaries() const { return boundaries_; }

  // The viseme segments of a stop whose closure (its first `phoneme.closure` samples) is
  // known: the closure shows the first viseme (PP for p b, the tongue's DD or kk for the
  // others), the release the last one; a lone PP opens at the release, which then shows the
  // sound that follows (`next`: its first viseme, sil for a pause or the end).
  std::vector<VisemeSegment> stop_segments(const PhonemeSegment& phoneme, std::uint32_t phoneme_index,
                                           const MappedPhoneme& mapped, Viseme next) const;

 private:
  using Table = std::unordered_map<std::string, std::vector<Viseme>>;
  const std::vector<Viseme>* find(const Table* language_table, const std::string& symbol) const;
  const Table* language_table(std::string_view language) const;
  std::string strip_modifiers(std::string_view ipa) const;
  bool decompose(const Table* language_table, std::string_view symbol, std::vector<Viseme>& out) const;

  Table general_;
  std::vector<std::pair<std::string, Table>> languages_;  // longest code first
  std::vector<std::string> strip_;
  std::vector<std::string> ignore_;
  double first_share_ = 0;
  BoundaryTunables boundaries_;
  std::vector<std::pair<std::string, std::vector<std::string>>> digraphs_;  // language prefix, longest first
  std::vector<Viseme> fallback_;
  std::size_t longest_key_ = 1;  // in bytes, bounds the decomposition search
};

}  // namespace avspeech
