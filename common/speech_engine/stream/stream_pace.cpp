#include "common/speech_engine/stream/stream_pace.hpp"

namespace avspeech {
namespace {

// Less audio than this says little of a voice's rate: a short piece is mostly its pauses.
constexpr std::chrono::seconds kMeasuredEnough{1};
constexpr int kWindowSlots = 64;

}  // namespace

void StreamPace::arrived(std::size_t bytes, Clock::time_point at) {
  if (bytes == 0) return;  // an empty one (an OpenStream without text) says nothing of a rate
  if (!first_fragment_)
    first_fragment_ = at;
  else
    bytes_after_first_ += bytes;
  last_fragment_ = at;
  ++fragments_;
  if (window_ <= Clock::duration::zero()) return;
  // Fragments close together share an entry: however many a client sends, the window holds
  // at most kWindowSlots of them (its edge is then this coarse, a 64th of it).
  if (!recent_.empty() && at - recent_.back().first < window_ / kWindowSlots)
    recent_.back().second += bytes;
  else
    recent_.emplace_back(at, bytes);
  while (!recent_.empty() && recent_.front().first <= at - window_) recent_.pop_front();
}

void StreamPace::spoken(std::size_t bytes, Clock::duration audio) {
  spoken_bytes_ += bytes;
  spoken_audio_ += audio;
}

std::optional<double> StreamPace::text_bytes_per_s(Clock::time_point now) const {
  if (fragments_ < 2 || now <= *first_fragment_) return std::nullopt;
  if (window_ > Clock::duration::zero() && now - *first_fragment_ > window_) {
    std::uint64_t bytes = 0;
    for (const auto& [at, n] : recent_)
      if (at > now - window_) bytes += n;
    return static_cast<double>(bytes) / std::chrono::duration<double>(window_).count();
  }
  return static_cast<double>(bytes_after_first_) / std::chrono::duration<double>(now - *first_fragment_).count();
}

std::optional<StreamPace::Clock::duration> StreamPace::fragment_interval() const {
  if (fragments_ < 2) return std::nullopt;
  return (*last_fragment_ - *first_fragment_) / static_cast<Clock::rep>(fragments_ - 1);
}

double StreamPace::speech_bytes_per_s() const {
  if (spoken_audio_ < kMeasuredEnough || spoken_bytes_ == 0) return prior_;
  return static_cast<double>(spoken_bytes_) / std::chrono::duration<double>(spoken_audio_).count();
}

}  // namespace avspeech
