#pragma once
// How fast a stream's text arrives and how fast its speech says it: what the start rule
// (speech_covers_next_cut, piece_cutter.hpp) weighs the buffered speech against. A value
// fed by TextStream under its lock; the clock's readings are passed in.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

namespace avspeech {

class StreamPace {
 public:
  using Clock = std::chrono::steady_clock;

  // `prior_speech_bytes_per_s`: the speech's rate until the stream's own pieces say it.
  // `window`: the text's rate is what came over the last this long (zero: since its first
  // fragment), so that it follows a typist who speeds up or slows down.
  explicit StreamPace(double prior_speech_bytes_per_s, Clock::duration window = Clock::duration::zero())
      : prior_(prior_speech_bytes_per_s), window_(window) {}

  void arrived(std::size_t bytes, Clock::time_point at);
  void spoken(std::size_t bytes, Clock::duration audio);

  // The text's bytes a second since its first fragment, up to `now` (a stall lowers it), or
  // over the last `window` once the text is older than that; none before a second fragment,
  // since one fragment says nothing of a rate.
  std::optional<double> text_bytes_per_s(Clock::time_point now) const;
  double speech_bytes_per_s() const;
  // The mean time from one fragment to the next; none before a second fragment.
  std::optional<Clock::duration> fragment_interval() const;

 private:
  double prior_;
  Clock::duration window_;
  // The fragments of the last window, those within a 64th of it of each other as one.
  std::deque<std::pair<Clock::time_point, std::size_t>> recent_;
  std::optional<Clock::time_point> first_fragment_, last_fragment_;
  std::uint64_t bytes_after_first_ = 0;
  std::uint64_t fragments_ = 0;
  std::uint64_t spoken_bytes_ = 0;
  Clock::duration spoken_audio_{};
};

}  // namespace avspeech
