#pragma once
// The 15 Oculus/MPEG-4 visemes: the one viseme set on the wire.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace avspeech {

enum class Viseme : std::uint8_t { sil, PP, FF, TH, DD, kk, CH, SS, nn, RR, aa, E, ih, oh, ou };

inline constexpr std::size_t kVisemeCount = 15;

std::string_view viseme_name(Viseme v);
std::optional<Viseme> viseme_from_name(std::string_view name);

inline constexpr std::array<Viseme, kVisemeCount> all_visemes() {
  std::array<Viseme, kVisemeCount> all{};
  for (std::size_t i = 0; i < kVisemeCount; ++i) all[i] = static_cast<Viseme>(i);
  return all;
}

}  // namespace avspeech
