#include "server/service/utterances.hpp"

#include <algorithm>
#include <memory>
#include <vector>

namespace avspeech {

namespace asio = boost::asio;

Utterances::Utterances(asio::io_context& io, Clients& clients) : io_(io), clients_(clients), timer_(io) {}

void Utterances::stop() {
  stopped_ = true;
  timed_.clear();
  timer_.cancel();
}

Utterance& Utterances::add(UtteranceId id, UtteranceOrigin origin, int sample_rate) {
  return utterances_.emplace(id, Utterance{id, origin, UtteranceTimeline(id, sample_rate)}).first->second;
}

Utterance* Utterances::find(UtteranceId id) {
  const auto it = utterances_.find(id);
  return it == utterances_.end() ? nullptr : &it->second;
}

const Utterance* Utterances::find(UtteranceId id) const {
  const auto it = utterances_.find(id);
  return it == utterances_.end() ? nullptr : &it->second;
}

std::size_t Utterances::live() const {
  return static_cast<std::size_t>(
      std::count_if(utterances_.begin(), utterances_.end(), [](const auto& u) { return u.second.live(); }));
}

std::uint32_t Utterances::waiting(UtteranceId current) const {
  std::uint32_t n = 0;
  for (const auto& [id, u] : utterances_)
    if (!u.started && u.live() && id != current) ++n;
  return n;
}

void Utterances::cancel_all() {
  std::vector<UtteranceId> live_ids;  // (cancel may end one, and an ended one may be forgotten)
  for (const auto& [id, u] : utterances_)
    if (u.live()) live_ids.push_back(id);
  for (const UtteranceId id : live_ids) cancel(id);
  for (auto& [id, u] : utterances_) u.cancelled = true;  // those whose end is out, too: nothing plays
}

bool Utterances::cancel(UtteranceId id) {
  Utterance* u = find(id);
  if (!u || !u->live()) return false;
  u->cancelled = true;
  if (u->synthesized && !u->started) end(id, v1::UtteranceEvent::CANCELLED, server_now());
  return true;
}

void Utterances::started(UtteranceId id, ServerTime at) {
  Utterance* u = find(id);
  if (!u || u->started) return;
  u->started = true;
  u->started_at = at;
  v1::UtteranceEvent e;
  e.set_kind(v1::UtteranceEvent::STARTED);
  send_at(at, {u->id, u->origin}, e);
}

void Utterances::end(UtteranceId id, v1::UtteranceEvent::Kind kind, ServerTime at, const std::string& message) {
  auto it = utterances_.find(id);
  if (it == utterances_.end() || it->second.ended) return;
  const EventAddress to{id, it->second.origin};
  // Heard to its end: the words and marks not yet reported (a mark on its last sample, or all
  // of them when the end is read late) go out at the same instant, before the end.
  if (kind == v1::UtteranceEvent::FINISHED)
    report_words_and_marks(it->second, std::nullopt,
                           [&](v1::UtteranceEvent e, Audience audience) { send_at(at, to, std::move(e), audience); });
  v1::UtteranceEvent e;
  e.set_kind(kind);
  e.set_message(message.empty() ? it->second.notes : message);
  send_at(at, to, e);
  if (at <= server_now()) {
    utterances_.erase(it);
    return;
  }
  it->second.ended = true;
  auto timer = std::make_shared<asio::steady_timer>(io_, at);
  timer->async_wait([this, timer, id](boost::system::error_code ec) {
    if (!ec) utterances_.erase(id);
  });
}

void Utterances::report_heard(UtteranceId id, double position, ServerTime now) {
  Utterance* u = find(id);
  if (!u || !u->started) return;
  const EventAddress to{u->id, u->origin};
  // Never before STARTED: a word on the first sample can be read heard a fraction of a
  // sample before the STARTED's time comes (the clock's line runs ahead by up to a sample).
  const ServerTime at = std::max(now, u->started_at);
  report_words_and_marks(*u, position,
                         [&](v1::UtteranceEvent e, Audience audience) { send_at(at, to, std::move(e), audience); });
}

void Utterances::report_words_and_marks(Utterance& u, std::optional<double> position, const EmitEvent& emit) {
  const auto report = [&](v1::UtteranceEvent::Kind kind, const std::string& name, SampleIndex at) {
    v1::UtteranceEvent e;
    e.set_kind(kind);
    (kind == v1::UtteranceEvent::WORD ? e.mutable_word() : e.mutable_mark())->assign(name);
    e.set_position(at);
    emit(std::move(e), kind == v1::UtteranceEvent::WORD ? Audience::word_subscribers : Audience::subscribers);
  };
  const auto heard = [&](SampleIndex at) { return !position || static_cast<double>(at) <= *position; };
  const auto& words = u.timeline.words();
  const auto& marks = u.timeline.marks();
  // Words and marks in text order, however many one call reaches: a mark sits on the sample
  // of the word that follows it, so at one sample the mark goes first.
  for (;;) {
    const bool word_due = u.next_word < words.size() && heard(words[u.next_word].start);
    const bool mark_due = u.next_mark < marks.size() && heard(marks[u.next_mark].position);
    if (mark_due && (!word_due || marks[u.next_mark].position <= words[u.next_word].start)) {
      report(v1::UtteranceEvent::MARK, marks[u.next_mark].name, marks[u.next_mark].position);
      ++u.next_mark;
    } else if (word_due) {
      report(v1::UtteranceEvent::WORD, words[u.next_word].text, words[u.next_word].start);
      ++u.next_word;
    } else {
      break;
    }
  }
}

void Utterances::send_at(ServerTime at, const EventAddress& to, v1::UtteranceEvent event, Audience audience) {
  if (stopped_) return;
  event.set_server_time_ns(to_ns(at));
  const bool sooner = timed_.empty() || at < timed_.begin()->first;
  timed_.emplace(at, Timed{to, std::move(event), audience});  // after any of the same time
  send_due();
  if (sooner && !timed_.empty()) wait_for_next();
}

void Utterances::send_due() {
  const ServerTime now = server_now();
  while (!timed_.empty() && timed_.begin()->first <= now) {
    auto due = timed_.extract(timed_.begin());
    send(due.mapped().to, std::move(due.mapped().event), due.mapped().audience);
  }
}

void Utterances::wait_for_next() {
  timer_.expires_at(timed_.begin()->first);  // cancels the wait for a later one
  timer_.async_wait([this](boost::system::error_code ec) {
    if (ec || stopped_) return;  // cancelled for a sooner event (or the service is stopping)
    send_due();
    if (!timed_.empty()) wait_for_next();
  });
}

void Utterances::send(const EventAddress& to, v1::UtteranceEvent event, Audience audience) {
  event.set_utterance(to.utterance);
  event.set_request_id(to.origin.request_id);
  v1::Envelope e;
  *e.mutable_utterance_event() = std::move(event);
  clients_.send_to_controls(e, [&](const ServiceClient& client) {
    switch (audience) {
      case Audience::word_subscribers: return client.word_events;
      case Audience::subscribers: return client.subscribed;
      case Audience::owner_and_subscribers: return client.subscribed || client.id() == to.origin.owner;
    }
    return false;
  });
}

}  // namespace avspeech
