#include "client/cli/stdin_stream.hpp"

#include <array>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string_view>

#include <poll.h>
#include <unistd.h>

#include "client/cli/remote_options.hpp"
#include "client/cli/utterance_events.hpp"

namespace avspeech::cli {
namespace {

// At most this much of standard input goes in one AppendStream: no more than the smallest
// stream buffer and fragment limit a server may have (1 KiB), so that a fragment always fits
// once the stream's unspoken text has been spoken. A chat tool writes a few bytes at a time;
// reads this large only happen when the server made us wait, or from a file.
constexpr std::size_t kReadBytes = 1024;
// After ERROR_QUEUE_FULL (the stream's unspoken text is at its bound) the same fragment is
// sent again this much later: speech takes tens of milliseconds a word to use text up, so a
// shorter wait only asks more often, a longer one could let the speech run dry.
constexpr std::chrono::milliseconds kRetryAfter{50};
// A stream that was stopped is forgotten at once, so its appends are refused before its
// CANCELLED event comes (once the sound has stopped): this long is given to the event, which
// says why better than the refusal does.
constexpr std::chrono::milliseconds kEndEventGrace{1000};

class StdinStream {
 public:
  StdinStream(ServerConnection& connection, std::uint64_t stream, std::chrono::milliseconds timeout)
      : connection_(connection), stream_(stream), timeout_(timeout) {}

  int run(const std::vector<v1::Envelope>& early) {
    for (const auto& e : early) see(e);
    std::array<char, kReadBytes> buffer{};
    for (;;) {
      if (ended_ && *ended_ != 0) return *ended_;  // stopped or interrupted while text was still coming
      if (!input_ready()) continue;
      const ssize_t n = ::read(STDIN_FILENO, buffer.data(), buffer.size());
      if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (n < 0) throw std::runtime_error(std::string("cannot read standard input: ") + std::strerror(errno));
      if (n == 0) return close();
      if (ended_) return cut_short();
      if (auto failed = append(std::string_view(buffer.data(), static_cast<std::size_t>(n)))) return *failed;
    }
  }

 private:
  void see(const v1::Envelope& message) {
    if (auto done = follow_event(message, stream_)) ended_ = done;
  }

  v1::Envelope ask(const v1::Request& request) {
    return connection_.await_answer(connection_.send(request), timeout_, [&](const v1::Envelope& e) { see(e); });
  }

  // Waits until standard input has data or has ended (true), or the server sent something
  // (false, the events printed).
  bool input_ready() {
    while (connection_.has_pending()) see(*connection_.receive(timeout_));
    if (ended_ && *ended_ != 0) return false;
    std::array<pollfd, 2> files{{{STDIN_FILENO, POLLIN, 0}, {connection_.native_handle(), POLLIN, 0}}};
    if (::poll(files.data(), files.size(), -1) < 0) {
      if (errno == EINTR) return false;
      throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
    }
    if (files[1].revents != 0)
      if (auto message = connection_.receive(timeout_)) see(*message);  // throws if the server closed
    return files[0].revents != 0;
  }

  // Sends one fragment until the server takes it: on ERROR_QUEUE_FULL it waits and sends the
  // same bytes again. The exit status if it could not.
  std::optional<int> append(std::string_view bytes) {
    v1::Request request;
    request.mutable_append_stream()->set_stream(stream_);
    request.mutable_append_stream()->set_utf8(std::string(bytes));
    for (;;) {
      const v1::Envelope answer = ask(request);
      if (answer.has_result()) return std::nullopt;
      if (answer.has_error() && answer.error().code() == v1::ERROR_QUEUE_FULL && !ended_) {
        if (!told_to_wait_)
          std::cerr << "avspeech: stream " << stream_ << ": the server holds as much unspoken text as it takes; "
                    << "the rest follows as it is spoken\n";
        told_to_wait_ = true;
        pause(kRetryAfter);
        if (!ended_) continue;
      }
      return failure(answer, true);
    }
  }

  // The exit status after `answer` refused a fragment (`text_lost`) or the close: the
  // utterance's end if it has ended (stopped, interrupted; or finished, which only loses the
  // text that was refused), else the refusal.
  int failure(const v1::Envelope& answer, bool text_lost) {
    if (!ended_) pause(kEndEventGrace);
    if (ended_) return *ended_ == 0 && text_lost ? cut_short() : *ended_;
    print(answer);
    return refused(answer);
  }

  // The utterance finished while text was still coming: the server ended the stream (it does
  // when no text comes for a while), and what came since is not spoken.
  int cut_short() {
    std::cerr << "avspeech: stream " << stream_ << " ended before its input did (the server ends a stream that "
              << "gets no text for a while): the rest was not spoken\n";
    return 1;
  }

  // Lets `time` pass, printing the utterance's events meanwhile.
  void pause(std::chrono::milliseconds time) {
    const auto until = std::chrono::steady_clock::now() + time;
    for (auto now = std::chrono::steady_clock::now(); now < until && !ended_; now = std::chrono::steady_clock::now())
      if (auto message = connection_.receive(std::chrono::ceil<std::chrono::milliseconds>(until - now))) see(*message);
  }

  // End of input: closes the stream and waits until the utterance has been heard.
  int close() {
    v1::Request request;
    request.mutable_close_stream()->set_stream(stream_);
    const v1::Envelope answer = ask(request);
    if (!answer.has_result()) return failure(answer, false);
    if (ended_) return *ended_;
    print(answer);  // StreamState: received_bytes says how much of the input the server took
    return wait_until_heard(connection_, stream_, {});
  }

  ServerConnection& connection_;
  const std::uint64_t stream_;
  const std::chrono::milliseconds timeout_;
  std::optional<int> ended_;  // the exit status, once the utterance has ended
  bool told_to_wait_ = false;  // said once that the server makes us wait
};

}  // namespace

int stream_standard_input(ServerConnection& connection, std::uint64_t stream, const std::vector<v1::Envelope>& early,
                          std::chrono::milliseconds timeout) {
  return StdinStream(connection, stream, timeout).run(early);
}

}  // namespace avspeech::cli
