#pragma once
// The audio of one utterance from elsewhere while it arrives: bytes of PCM appended on the
// network thread (or by a capture device's reader), taken by the engine's thread as whole
// frames. A piece that would overflow the stream's buffer is refused whole, so nothing is half
// taken and the sender can send it again once some has played.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "common/speech_engine/listen/pcm_format.hpp"
#include "common/speech_engine/stream/text_stream.hpp"

namespace avspeech {

struct AudioStreamLimits {
  std::chrono::milliseconds max_buffered{30000};  // arrived and not yet taken by the engine
  std::chrono::milliseconds max_total{3600000};   // the whole utterance
};

class AudioStream {
 public:
  using Clock = std::chrono::steady_clock;

  struct State {
    std::uint64_t received_bytes = 0;
    std::uint64_t buffered_bytes = 0;  // of which not yet taken by the engine
    bool closed = false;
    bool over = false;  // the engine has stopped reading it (played to the end, or cancelled)
  };

  AudioStream(PcmFormat format, AudioStreamLimits limits);
  AudioStream(const AudioStream&) = delete;
  AudioStream& operator=(const AudioStream&) = delete;

  const PcmFormat& format() const { return format_; }
  // How long `bytes` of this stream's audio play.
  std::chrono::milliseconds duration_of(std::uint64_t bytes) const;

  // Producer side (any thread).
  std::optional<StreamRefusal> append(std::string_view bytes);
  // No more audio. Returns how many bytes of an unfinished frame it dropped (0: none).
  std::size_t close();
  State state() const;
  Clock::duration idle_for() const;

  // Engine side. Waits up to `wait` for audio, then moves the whole frames that arrived to the
  // end of `out`. false once the stream is closed and all of it has been taken.
  bool take(std::string& out, std::chrono::milliseconds wait);
  // The engine will not read it again: later pieces are refused.
  void end();

 private:
  const PcmFormat format_;
  const std::uint64_t max_buffered_bytes_;
  const std::uint64_t max_total_bytes_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::string buffered_;  // whole frames, then the start of one still arriving
  std::uint64_t received_ = 0;
  bool closed_ = false;
  bool over_ = false;
  Clock::time_point last_piece_;
};

}  // namespace avspeech
