#include "common/speech_engine/stream/text_stream.hpp"

#include "common/utf8.hpp"
#include "common/speech_engine/stream/piece_cutter.hpp"

namespace avspeech {
namespace {

// How often a waiting engine looks again at the time rules and its cancel flag; a fragment
// wakes it at once.
constexpr std::chrono::milliseconds kRecheck{5};

std::chrono::milliseconds ms(TextStream::Clock::duration d) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(d);
}

}  // namespace

TextStream::TextStream(StreamRules rules, StreamLimits limits, bool ssml)
    : rules_(std::move(rules)),
      limits_(limits),
      ssml_(ssml),
      pace_(rules_.speech_bytes_per_s, rules_.rate_window),
      last_fragment_(Clock::now()) {}

std::optional<StreamRefusal> TextStream::append(std::string_view bytes) {
  std::lock_guard lock(mutex_);
  if (closed_ || over_)
    return StreamRefusal{StreamRefusal::Kind::not_open, over_ ? "the stream's utterance is over" : "the stream is closed"};
  if (received_ + bytes.size() > limits_.max_total_bytes)
    return StreamRefusal{StreamRefusal::Kind::too_long, "the stream's text would be " +
                                                            std::to_string(received_ + bytes.size()) +
                                                            " bytes; the limit is " +
                                                            std::to_string(limits_.max_total_bytes)};
  if (bytes.size() > limits_.max_unspoken_bytes)
    return StreamRefusal{StreamRefusal::Kind::too_large,
                         "the fragment is " + std::to_string(bytes.size()) + " bytes, more than the stream's buffer of " +
                             std::to_string(limits_.max_unspoken_bytes) + ": send it in smaller pieces"};
  if (unspoken_.size() + bytes.size() > limits_.max_unspoken_bytes) {
    last_fragment_ = Clock::now();
    return StreamRefusal{StreamRefusal::Kind::buffer_full,
                         "the stream holds " + std::to_string(unspoken_.size()) +
                             " bytes not yet spoken; its limit is " + std::to_string(limits_.max_unspoken_bytes) +
                             ": send the fragment again once some is spoken"};
  }
  if (bytes.find('\0') != std::string_view::npos)
    return StreamRefusal{StreamRefusal::Kind::invalid_text, "the fragment contains a NUL byte"};
  // The character still arriving from the last fragment, completed by this one, must be valid too.
  const std::size_t pending = utf8::incomplete_tail(unspoken_);
  std::string joined = unspoken_.substr(unspoken_.size() - pending);
  joined.append(bytes);
  const std::size_t tail = utf8::incomplete_tail(joined);
  if (auto bad = utf8::first_invalid_byte(std::string_view(joined).substr(0, joined.size() - tail)))
    return StreamRefusal{StreamRefusal::Kind::invalid_text,
                         "the fragment is not valid UTF-8 (its byte " +
                             std::to_string(static_cast<long long>(*bad) - static_cast<long long>(pending)) + ")"};
  unspoken_.append(bytes);
  received_ += bytes.size();
  last_fragment_ = Clock::now();
  pace_.arrived(bytes.size(), last_fragment_);
  arrived_.notify_all();
  return std::nullopt;
}

std::size_t TextStream::close() {
  std::lock_guard lock(mutex_);
  if (closed_) return 0;
  closed_ = true;
  const std::size_t dropped = utf8::incomplete_tail(unspoken_);
  unspoken_.resize(unspoken_.size() - dropped);
  arrived_.notify_all();
  return dropped;
}

void TextStream::end() {
  std::lock_guard lock(mutex_);
  over_ = true;
}

TextStream::State TextStream::state() const {
  std::lock_guard lock(mutex_);
  return {received_, unspoken_.size(), closed_, over_};
}

TextStream::Clock::duration TextStream::idle_for() const {
  std::lock_guard lock(mutex_);
  return Clock::now() - last_fragment_;
}

void TextStream::spoken(std::size_t bytes, Clock::duration audio) {
  std::lock_guard lock(mutex_);
  started_ = true;
  pace_.spoken(bytes, audio);
}

std::optional<TextStream::Piece> TextStream::take_due(Clock::time_point now, Clock::duration unplayed) {
  const std::string_view complete(unspoken_.data(), unspoken_.size() - utf8::incomplete_tail(unspoken_));
  CutSituation situation;
  situation.closed = closed_;
  situation.started = started_;
  situation.unplayed = ms(unplayed);
  if (situation.unplayed < rules_.low_water && !complete.empty() && !held_since_) held_since_ = now;
  situation.idle = ms(now - last_fragment_);
  situation.held = held_since_ ? ms(now - *held_since_) : std::chrono::milliseconds(0);
  situation.text_bytes_per_s = pace_.text_bytes_per_s(now);
  situation.speech_bytes_per_s = pace_.speech_bytes_per_s();
  situation.fragment_interval = ms(pace_.fragment_interval().value_or(Clock::duration::zero()));
  const std::size_t cut = choose_cut(complete, situation, rules_, ssml_);
  if (cut == 0) return std::nullopt;
  Piece piece;
  piece.text = unspoken_.substr(0, cut);
  piece.first_code_point = taken_code_points_;
  unspoken_.erase(0, cut);
  taken_code_points_ += static_cast<std::uint32_t>(utf8::count_code_points(piece.text));
  held_since_.reset();
  piece.last = closed_ && unspoken_.empty();
  return piece;
}

std::optional<TextStream::Piece> TextStream::next_piece(const std::atomic<bool>& cancelled,
                                                        const std::function<Clock::duration()>& unplayed) {
  std::unique_lock lock(mutex_);
  for (;;) {
    if (cancelled) return std::nullopt;
    // Asked outside the lock: it reads the sink, which has nothing to do with the text.
    lock.unlock();
    const Clock::duration left = unplayed();
    lock.lock();
    while (auto piece = take_due(Clock::now(), left)) {
      if (is_speakable(piece->text, ssml_)) return piece;
      // Only spaces and punctuation: a call for it would add a pause that the text does not have.
    }
    if (closed_ && unspoken_.empty()) return std::nullopt;
    arrived_.wait_for(lock, kRecheck);
  }
}

}  // namespace avspeech
