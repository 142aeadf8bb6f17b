#include "server/web/page_connections.hpp"

namespace avspeech::web {

PageConnections::Added PageConnections::add(std::string peer, std::function<void()> close, Clock::time_point now) {
  Added added{next_id_++, {}};
  while (!connections_.empty() && connections_.size() >= budget_) {
    const auto v = victim(false);
    added.pushed_out = v->second.peer;
    auto end = std::move(v->second.close);
    connections_.erase(v);
    end();  // its session's remove() later finds nothing: it is gone already
  }
  connections_.emplace(added.id, Entry{std::move(close), std::move(peer), true, now});
  return added;
}

void PageConnections::waiting(std::uint64_t id, Clock::time_point now) {
  const auto it = connections_.find(id);
  if (it == connections_.end()) return;
  it->second.idle = true;
  it->second.since = now;
}

void PageConnections::busy(std::uint64_t id) {
  const auto it = connections_.find(id);
  if (it == connections_.end() || !it->second.idle) return;
  it->second.idle = false;  // `since` stays: how long it has held its slot without a request
}

bool PageConnections::close_idlest() {
  const auto v = victim(true);
  if (v == connections_.end()) return false;
  auto end = std::move(v->second.close);
  connections_.erase(v);
  end();
  return true;
}

std::map<std::uint64_t, PageConnections::Entry>::iterator PageConnections::victim(bool idle_only) {
  auto best = connections_.end();
  for (auto it = connections_.begin(); it != connections_.end(); ++it) {
    if (idle_only && !it->second.idle) continue;
    if (best == connections_.end() || (it->second.idle && !best->second.idle) ||
        (it->second.idle == best->second.idle && it->second.since < best->second.since))
      best = it;
  }
  return best;
}

}  // namespace avspeech::web
