#pragma once
// The web listener's HTTP connections that are not (yet) WebSockets, with a small budget of
// their own (--web-max-page-connections): a newcomer past it closes the one that has waited
// longest for its next request (or, if every one is busy, the oldest), so that idle or
// keep-alive sockets can never keep a page or a WebSocket out. A connection leaves the
// budget when it upgrades: from then on it is counted with the TCP ones (ConnectionRegistry).
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

namespace avspeech::web {

class PageConnections {
 public:
  using Clock = std::chrono::steady_clock;

  explicit PageConnections(std::size_t budget) : budget_(budget) {}

  struct Added {
    std::uint64_t id;        // the newcomer's
    std::string pushed_out;  // the peer closed to make room for it; empty if none was
  };
  // Takes a new connection of `peer` (`close` ends it at once), idle from `now`, closing
  // another first when the budget is spent.
  Added add(std::string peer, std::function<void()> close, Clock::time_point now);
  // It waits for its next request (idle) from `now`, or is busy with one.
  void waiting(std::uint64_t id, Clock::time_point now);
  void busy(std::uint64_t id);
  // It ended, or became a WebSocket. Unknown ids are ignored.
  void remove(std::uint64_t id) { connections_.erase(id); }
  // Out of descriptors: closes the one idle longest; false if none is idle.
  bool close_idlest();

  std::size_t size() const { return connections_.size(); }
  std::size_t budget() const { return budget_; }

 private:
  struct Entry {
    std::function<void()> close;
    std::string peer;
    bool idle = false;
    Clock::time_point since;  // idle since, or busy since
  };
  // The one to close: the longest idle, else the oldest busy.
  std::map<std::uint64_t, Entry>::iterator victim(bool idle_only);

  std::size_t budget_;
  std::map<std::uint64_t, Entry> connections_;
  std::uint64_t next_id_ = 1;
};

}  // namespace avspeech::web
