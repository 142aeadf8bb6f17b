#include "client/cli/audio_sender.hpp"

#include <iostream>
#include <optional>

#include "client/cli/remote_options.hpp"
#include "client/cli/utterance_events.hpp"

namespace avspeech::cli {
namespace {

// After ERROR_QUEUE_FULL the same piece goes again this much later: the stream plays 100 ms of
// its buffer meanwhile, a piece's worth.
constexpr std::chrono::milliseconds kPieceRetryAfter{100};

class AudioSender {
 public:
  AudioSender(ServerConnection& connection, std::uint64_t stream, std::chrono::milliseconds timeout)
      : connection_(connection), stream_(stream), timeout_(timeout) {}

  int run(AudioInput& input, const std::vector<v1::Envelope>& early) {
    for (const auto& e : early) see(e);
    const std::size_t piece = audio_piece_bytes(input);
    for (std::string pcm = input.read(piece); !pcm.empty(); pcm = input.read(piece)) {
      if (ended_) return *ended_ == 0 ? cut_short() : *ended_;
      if (auto failed = append(pcm)) return *failed;
    }
    v1::Request request;
    request.mutable_close_audio()->set_stream(stream_);
    const v1::Envelope answer = ask(request);
    if (ended_) return *ended_;
    print(answer);  // AudioState: received_ms says how much of the audio the server took
    if (!answer.has_result()) return refused(answer);
    return wait_until_heard(connection_, stream_, {});
  }

 private:
  void see(const v1::Envelope& message) {
    if (auto done = follow_event(message, stream_)) ended_ = done;
  }

  v1::Envelope ask(const v1::Request& request) {
    return connection_.await_answer(connection_.send(request), timeout_, [&](const v1::Envelope& e) { see(e); });
  }

  std::optional<int> append(const std::string& pcm) {
    v1::Request request;
    request.mutable_append_audio()->set_stream(stream_);
    request.mutable_append_audio()->set_pcm(pcm);
    for (;;) {
      const v1::Envelope answer = ask(request);
      if (answer.has_result()) return std::nullopt;
      if (ended_) return *ended_ == 0 ? cut_short() : *ended_;
      if (answer.has_error() && answer.error().code() == v1::ERROR_QUEUE_FULL) {
        wait(kPieceRetryAfter);
        continue;
      }
      print(answer);
      return refused(answer);
    }
  }

  // Lets `time` pass, following the utterance's events meanwhile.
  void wait(std::chrono::milliseconds time) {
    const auto until = std::chrono::steady_clock::now() + time;
    for (auto now = std::chrono::steady_clock::now(); now < until && !ended_; now = std::chrono::steady_clock::now())
      if (auto message = connection_.receive(std::chrono::ceil<std::chrono::milliseconds>(until - now))) see(*message);
  }

  int cut_short() {
    std::cerr << "avspeech: audio " << stream_ << " ended before its input did (stopped, or the server ended a "
              << "stream that got no audio for a while): the rest was not played\n";
    return 1;
  }

  ServerConnection& connection_;
  const std::uint64_t stream_;
  const std::chrono::milliseconds timeout_;
  std::optional<int> ended_;
};

}  // namespace

std::size_t audio_piece_bytes(const AudioInput& input) {
  const PcmFormat& f = input.format();
  const int ms = input.live() ? 20 : 100;
  return static_cast<std::size_t>(f.sample_rate) * static_cast<std::size_t>(ms) / 1000 * f.bytes_per_frame();
}

int send_audio(ServerConnection& connection, AudioInput& input, std::uint64_t stream,
               const std::vector<v1::Envelope>& early, std::chrono::milliseconds timeout) {
  return AudioSender(connection, stream, timeout).run(input, early);
}

}  // namespace avspeech::cli
