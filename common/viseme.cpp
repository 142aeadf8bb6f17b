#include "common/viseme.hpp"

namespace avspeech {
namespace {
constexpr std::array<std::string_view, kVisemeCount> kNames = {
    "sil", "PP", "FF", "TH", "DD", "kk", "CH", "SS", "nn", "RR", "aa", "E", "ih", "oh", "ou"};
}

std::string_view viseme_name(Viseme v) { return kNames.at(static_cast<std::size_t>(v)); }

std::optional<Viseme> viseme_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i)
    if (kNames[i] == name) return static_cast<Viseme>(i);
  return std::nullopt;
}

}  // namespace avspeech
