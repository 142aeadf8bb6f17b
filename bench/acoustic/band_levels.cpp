#include "bench/acoustic/band_levels.hpp"

#include "bench/acoustic/glottal_period.hpp"
#include "bench/acoustic/short_time_spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace avspeech::acoustic {
namespace {

std::uint32_t u32(const char* p) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(p[0])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(p[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(p[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(p[3])) << 24;
}
std::uint16_t u16(const char* p) {
  return static_cast<std::uint16_t>(static_cast<unsigned char>(p[0]) | static_cast<unsigned char>(p[1]) << 8);
}

}  // namespace

Recording read_wav(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < 12 || bytes.compare(0, 4, "RIFF") != 0 || bytes.compare(8, 4, "WAVE") != 0)
    throw std::runtime_error(path.string() + ": not a WAV file");
  Recording r;
  bool format_ok = false;
  for (std::size_t at = 12; at + 8 <= bytes.size();) {
    const std::string id = bytes.substr(at, 4);
    const std::size_t size = u32(bytes.data() + at + 4);
    const char* body = bytes.data() + at + 8;
    if (at + 8 + size > bytes.size() && id != "data") break;
    if (id == "fmt ") {
      format_ok = size >= 16 && u16(body) == 1 && u16(body + 2) == 1 && u16(body + 14) == 16;
      r.sample_rate = static_cast<int>(u32(body + 4));
    } else if (id == "data") {
      const std::size_t n = std::min(size, bytes.size() - at - 8) / 2;
      r.samples.resize(n);
      std::memcpy(r.samples.data(), body, n * 2);
    }
    at += 8 + size + (size & 1);
  }
  if (!format_ok || r.sample_rate <= 0) throw std::runtime_error(path.string() + ": not 16-bit mono PCM");
  return r;
}

BandLevels::BandLevels(const Recording& recording) {
  std::array<std::pair<std::size_t, std::size_t>, 4> bands{};  // all, low, mid, high
  for_each_spectrum(recording, kWindowSeconds, kHopSeconds, 0, [&](const SpectrumFrame& f) {
    const std::size_t n = f.bins->size();
    if (f.index == 0) {
      const auto bin = [&](double hz) { return std::min<std::size_t>(n / 2, static_cast<std::size_t>(hz / f.bin_hz)); };
      bands = {{{0, n / 2}, {0, bin(400)}, {bin(800), bin(3500)}, {bin(3500), bin(8000)}}};
    }
    auto& level = levels_.emplace_back();
    for (std::size_t b = 0; b < bands.size(); ++b) {
      double energy = 0;
      for (std::size_t j = bands[b].first; j <= bands[b].second; ++j) energy += std::norm((*f.bins)[j]);
      // Parseval: one-sided spectrum, normalised to the mean square of the windowed frame.
      level[b] = 10 * std::log10(2 * energy / (static_cast<double>(n) * f.power_gain) + 1.0);
    }
  });
  constexpr double kSilentDb = 20;
  const auto all = static_cast<std::size_t>(Band::all), high = static_cast<std::size_t>(Band::high),
             share = static_cast<std::size_t>(Band::high_share);
  // Frames whose window reaches into digital silence (within half a window of a silent
  // frame) count as silent too: a sound cut off at the gap splatters over every band.
  const auto half_window = static_cast<std::size_t>(kWindowSeconds / kHopSeconds / 2);
  std::vector<bool> silent(levels_.size(), false);
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    if (levels_[k][all] >= kSilentDb) continue;
    for (std::size_t j = k > half_window ? k - half_window : 0; j <= std::min(levels_.size() - 1, k + half_window); ++j)
      silent[j] = true;
  }
  // Where the sound is periodic, the mean power of the frames over one glottal period
  // centred on the frame (the frames at its ends weighed by the part of them inside): the
  // sound's energy per period. A 10 ms window sees one pulse or two, and its level swings by
  // up to 14 dB with each (fr "y m"); over any whole period the swing averages out. It
  // spreads a change by half a period on each side (level_change.cpp takes half of that
  // off, as of the window's spread). Not in digital silence or next to it.
  const GlottalPeriod glottal(recording);
  synchronous_ = levels_;
  periods_.assign(levels_.size(), 0);
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    const double period = silent[k] ? 0 : glottal.at_frame(k) / kHopSeconds;  // frames
    periods_[k] = period * kHopSeconds;
    if (period <= 0) continue;
    const double lo = static_cast<double>(k) - period / 2, hi = static_cast<double>(k) + period / 2;
    for (std::size_t b = 0; b <= high; ++b) {
      double sum = 0;
      for (auto j = static_cast<long long>(std::floor(lo + 0.5)); j <= static_cast<long long>(std::ceil(hi - 0.5)); ++j) {
        const double inside = std::min(hi, static_cast<double>(j) + 0.5) - std::max(lo, static_cast<double>(j) - 0.5);
        const auto at = static_cast<std::size_t>(std::clamp<long long>(j, 0, static_cast<long long>(levels_.size()) - 1));
        if (inside > 0) sum += inside * (std::pow(10.0, levels_[at][b] / 10) - 1);
      }
      synchronous_[k][b] = 10 * std::log10(sum / period + 1.0);
    }
  }
  for (auto* series : {&levels_, &synchronous_}) {
    double last_share = 0;
    for (std::size_t k = 0; k < series->size(); ++k) {
      if (!silent[k]) last_share = (*series)[k][high] - (*series)[k][all];
      (*series)[k][share] = last_share;
    }
  }
}

double BandLevels::glottal_period(std::size_t k) const {
  return periods_.empty() ? 0 : periods_[std::min(k, periods_.size() - 1)];
}

double BandLevels::at(Band b, double seconds) const {
  if (levels_.empty()) return 0;
  const auto k = static_cast<long long>(std::llround(seconds / kHopSeconds));
  return level(b, static_cast<std::size_t>(std::clamp<long long>(k, 0, static_cast<long long>(levels_.size()) - 1)));
}

}  // namespace avspeech::acoustic
