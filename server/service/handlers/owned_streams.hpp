#pragma once
// The streams a handler keeps open for its clients (streamed text, audio from elsewhere): each
// belongs to the connection that opened it, is found by its utterance id (0: the connection's
// newest open one), is closed when that connection goes or when it idles past a timeout (what
// arrived is still played), and is forgotten once the engine has stopped reading it.
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/speech_engine/stream/text_stream.hpp"
#include "server/service/clients.hpp"
#include "server/service/reply.hpp"
#include "common/timeline.hpp"

namespace avspeech {

// The Error code for a piece a stream refused.
inline v1::ErrorCode refusal_code(StreamRefusal::Kind kind) {
  switch (kind) {
    case StreamRefusal::Kind::buffer_full: return v1::ERROR_QUEUE_FULL;  // send it again later
    case StreamRefusal::Kind::too_large: return v1::ERROR_TOO_LARGE;
    case StreamRefusal::Kind::invalid_text:
    case StreamRefusal::Kind::too_long:
    case StreamRefusal::Kind::not_open: break;
  }
  return v1::ERROR_INVALID_ARGUMENT;
}

// Stream: TextStream or AudioStream, with state() (.closed, .over), close() and idle_for().
template <typename Stream>
class OwnedStreams {
 public:
  using State = typename Stream::State;
  struct Hooks {
    std::string noun;  // "stream", "audio stream": in the errors
    // Whether a stream still has something waiting to be played: a stream queued behind
    // others is not idle while it waits.
    std::function<bool(const State&)> waiting;
    // Told when a stream is closed for idling, or because its connection went (`gone`).
    std::function<void(UtteranceId, const State&, bool gone, const std::string& client)> closed;
  };

  OwnedStreams(boost::asio::io_context& io, std::chrono::milliseconds idle_timeout, Hooks hooks)
      : timer_(io), idle_timeout_(idle_timeout), hooks_(std::move(hooks)) {
    watch_idle();
  }
  ~OwnedStreams() { close_all(); }  // the engine may still be waiting on one: nothing more will come
  OwnedStreams(const OwnedStreams&) = delete;
  OwnedStreams& operator=(const OwnedStreams&) = delete;

  void add(UtteranceId id, std::uint64_t owner, std::shared_ptr<Stream> stream) {
    streams_.emplace(id, Entry{owner, std::move(stream)});
  }

  // The stream a request names (0: the client's newest open one) and its id; sends the Error
  // and returns nothing when there is none, or it is another connection's.
  std::pair<UtteranceId, Stream*> find(const ServiceClient& client, std::uint64_t id, Reply& reply) {
    forget_finished();
    if (id == 0) {
      // The newest stream this connection still has open: handy when typing JSON lines by hand.
      for (auto it = streams_.rbegin(); it != streams_.rend(); ++it)
        if (it->second.owner == client.id() && !it->second.stream->state().closed)
          return {it->first, it->second.stream.get()};
      reply.error(v1::ERROR_INVALID_ARGUMENT, "this connection has no open " + hooks_.noun);
      return {0, nullptr};
    }
    const auto it = streams_.find(id);
    if (it == streams_.end()) {
      reply.error(v1::ERROR_INVALID_ARGUMENT, "no " + hooks_.noun + " " + std::to_string(id) + " (ended, or never opened)");
      return {0, nullptr};
    }
    if (it->second.owner != client.id()) {
      reply.error(v1::ERROR_INVALID_ARGUMENT, hooks_.noun + " " + std::to_string(id) + " belongs to another connection");
      return {0, nullptr};
    }
    return {it->first, it->second.stream.get()};
  }

  // Streams open on one connection.
  std::size_t open_by(std::uint64_t owner) {
    forget_finished();
    std::size_t n = 0;
    for (const auto& [id, entry] : streams_) {
      const State s = entry.stream->state();
      n += entry.owner == owner && !s.closed && !s.over;
    }
    return n;
  }

  void client_gone(const ServiceClient& client) {
    for (auto& [id, entry] : streams_) {
      if (entry.owner != client.id()) continue;
      const State s = entry.stream->state();
      if (s.closed || s.over) continue;
      entry.stream->close();
      hooks_.closed(id, s, true, client.name);
    }
    forget_finished();
  }

  // The service is stopping.
  void close_all() {
    timer_.cancel();
    for (auto& [id, entry] : streams_) entry.stream->close();
  }

 private:
  struct Entry {
    std::uint64_t owner = 0;  // the connection's link id
    std::shared_ptr<Stream> stream;
  };

  void forget_finished() {
    std::erase_if(streams_, [](const auto& entry) { return entry.second.stream->state().over; });
  }

  void watch_idle() {
    // Checked ten times per timeout, at least every 10 ms.
    timer_.expires_after(std::max(std::chrono::milliseconds(10), idle_timeout_ / 10));
    timer_.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      for (auto& [id, entry] : streams_) {
        const State s = entry.stream->state();
        if (s.closed || s.over || hooks_.waiting(s) || entry.stream->idle_for() < idle_timeout_) continue;
        entry.stream->close();
        hooks_.closed(id, s, false, {});
      }
      forget_finished();
      watch_idle();
    });
  }

  boost::asio::steady_timer timer_;
  const std::chrono::milliseconds idle_timeout_;
  const Hooks hooks_;
  std::map<UtteranceId, Entry> streams_;
};

}  // namespace avspeech
