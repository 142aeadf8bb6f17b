#pragma once
// The text of one streamed utterance while it arrives: fragments appended on the network
// thread, pieces taken on the engine's thread when the rules (piece_cutter.hpp) say a piece
// is due. Fragments may split a UTF-8 character anywhere; a fragment that would make the text
// invalid, or overflow the stream's limits, is refused whole, so that nothing is half taken.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "common/speech_engine/stream/stream_pace.hpp"
#include "common/speech_engine/stream/stream_rules.hpp"

namespace avspeech {

struct StreamLimits {
  std::size_t max_unspoken_bytes = 64 * 1024;  // arrived, not yet handed to synthesis
  std::size_t max_total_bytes = 1 << 20;       // all fragments together, as for one Speak
};

// Why a fragment was not taken.
struct StreamRefusal {
  enum class Kind {
    invalid_text,  // not UTF-8, or a NUL byte
    buffer_full,   // too much unspoken text: send it again once some is spoken
    too_large,     // larger than the whole buffer: it can never fit, send it in pieces
    too_long,      // the whole stream's text would pass its limit
    not_open,      // closed, or its utterance is over
  };
  Kind kind;
  std::string message;
};

class TextStream {
 public:
  using Clock = std::chrono::steady_clock;

  // One piece for one synthesis call.
  struct Piece {
    std::string text;
    std::uint32_t first_code_point = 0;  // of the whole stream's text: where word offsets start
    bool last = false;                   // nothing follows it
  };

  struct State {
    std::uint64_t received_bytes = 0;
    std::uint64_t unspoken_bytes = 0;
    bool closed = false;
    bool over = false;  // the engine has stopped reading it (spoken to the end, or cancelled)
  };

  TextStream(StreamRules rules, StreamLimits limits, bool ssml);
  TextStream(const TextStream&) = delete;
  TextStream& operator=(const TextStream&) = delete;

  // Network thread (any thread: all of it is under the stream's lock).
  std::optional<StreamRefusal> append(std::string_view bytes);
  // No more text. Returns how many bytes of an unfinished character it had to drop (0: none).
  std::size_t close();
  State state() const;
  Clock::duration idle_for() const;
  bool ssml() const { return ssml_; }

  // Engine thread. Waits until a piece is due, and returns it; nothing once the stream is
  // closed and spoken, or when `cancelled` is set. `unplayed` tells how much of the audio
  // handed over has not been played yet.
  std::optional<Piece> next_piece(const std::atomic<bool>& cancelled, const std::function<Clock::duration()>& unplayed);
  // A piece of `bytes` became `audio` long: the speech's rate, for the start rule.
  void spoken(std::size_t bytes, Clock::duration audio);
  // The engine will not read it again: later fragments are refused.
  void end();

 private:
  std::optional<Piece> take_due(Clock::time_point now, Clock::duration unplayed);

  const StreamRules rules_;
  const StreamLimits limits_;
  const bool ssml_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::string unspoken_;  // complete characters, then up to 3 bytes of one still arriving
  std::uint64_t received_ = 0;
  std::uint32_t taken_code_points_ = 0;
  bool closed_ = false;
  bool over_ = false;
  bool started_ = false;  // a piece has been spoken
  StreamPace pace_;
  Clock::time_point last_fragment_;
  std::optional<Clock::time_point> held_since_;  // the speech has waited for text since then
};

}  // namespace avspeech
