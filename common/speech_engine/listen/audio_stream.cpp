#include "common/speech_engine/listen/audio_stream.hpp"

namespace avspeech {
namespace {

std::uint64_t bytes_for(const PcmFormat& format, std::chrono::milliseconds d) {
  const auto frames = static_cast<std::uint64_t>(d.count()) * static_cast<std::uint64_t>(format.sample_rate) / 1000;
  return frames * format.bytes_per_frame();
}

}  // namespace

AudioStream::AudioStream(PcmFormat format, AudioStreamLimits limits)
    : format_(format), max_buffered_bytes_(bytes_for(format, limits.max_buffered)),
      max_total_bytes_(bytes_for(format, limits.max_total)), last_piece_(Clock::now()) {}

std::chrono::milliseconds AudioStream::duration_of(std::uint64_t bytes) const {
  const std::uint64_t frames = bytes / format_.bytes_per_frame();
  return std::chrono::milliseconds(frames * 1000 / static_cast<std::uint64_t>(format_.sample_rate));
}

std::optional<StreamRefusal> AudioStream::append(std::string_view bytes) {
  std::lock_guard lock(mutex_);
  if (closed_ || over_) return StreamRefusal{StreamRefusal::Kind::not_open, "the audio stream is closed"};
  if (bytes.size() > max_buffered_bytes_)
    return StreamRefusal{StreamRefusal::Kind::too_large,
                         "the piece holds " + std::to_string(duration_of(bytes.size()).count()) +
                             " ms of audio, more than the stream's whole buffer (" +
                             std::to_string(duration_of(max_buffered_bytes_).count()) + " ms): send it in pieces"};
  if (buffered_.size() + bytes.size() > max_buffered_bytes_)
    return StreamRefusal{StreamRefusal::Kind::buffer_full,
                         "the audio arrives faster than it plays: " +
                             std::to_string(duration_of(buffered_.size()).count()) +
                             " ms wait to be played, the limit is " +
                             std::to_string(duration_of(max_buffered_bytes_).count()) +
                             " ms; send this piece again once some has played"};
  if (received_ + bytes.size() > max_total_bytes_)
    return StreamRefusal{StreamRefusal::Kind::too_long, "the audio stream would pass its limit of " +
                                                            std::to_string(duration_of(max_total_bytes_).count()) +
                                                            " ms"};
  buffered_.append(bytes);
  received_ += bytes.size();
  last_piece_ = Clock::now();
  arrived_.notify_one();
  return std::nullopt;
}

std::size_t AudioStream::close() {
  std::lock_guard lock(mutex_);
  if (closed_) return 0;
  closed_ = true;
  const std::size_t partial = buffered_.size() % format_.bytes_per_frame();
  buffered_.resize(buffered_.size() - partial);
  arrived_.notify_one();
  return partial;
}

AudioStream::State AudioStream::state() const {
  std::lock_guard lock(mutex_);
  return State{received_, buffered_.size(), closed_, over_};
}

AudioStream::Clock::duration AudioStream::idle_for() const {
  std::lock_guard lock(mutex_);
  return Clock::now() - last_piece_;
}

bool AudioStream::take(std::string& out, std::chrono::milliseconds wait) {
  std::unique_lock lock(mutex_);
  const std::size_t frame = format_.bytes_per_frame();
  arrived_.wait_for(lock, wait, [&] { return closed_ || over_ || buffered_.size() >= frame; });
  const std::size_t whole = buffered_.size() - buffered_.size() % frame;
  out.append(buffered_, 0, whole);
  buffered_.erase(0, whole);
  return !(over_ || (closed_ && buffered_.empty()));
}

void AudioStream::end() {
  std::lock_guard lock(mutex_);
  over_ = true;
  buffered_.clear();
  arrived_.notify_one();
}

}  // namespace avspeech
