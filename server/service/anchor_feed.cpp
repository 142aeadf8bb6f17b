#include "server/service/anchor_feed.hpp"

#include <stdexcept>

#include "common/anchor_proto.hpp"
#include "common/protocol_constants.hpp"

namespace avspeech {

AnchorFeed::AnchorFeed(boost::asio::io_context& io, AudioClock& clock, Utterances& utterances, Clients& clients,
                       std::chrono::milliseconds poll_every, std::function<void()> publish_timelines)
    : timer_(io),
      clock_(clock),
      utterances_(utterances),
      clients_(clients),
      poll_every_(poll_every),
      publish_timelines_(std::move(publish_timelines)) {
  if (!publish_timelines_) throw std::invalid_argument("AnchorFeed: no publish_timelines");
}

void AnchorFeed::start() { poll(); }

void AnchorFeed::stop() {
  stopped_ = true;
  timer_.cancel();
}

void AnchorFeed::send_recent(ClientLink& link) const {
  for (const auto& anchor : recent_) {
    v1::Envelope a;
    *a.mutable_anchor() = anchor;
    link.send_uncounted(a);
  }
}

void AnchorFeed::poll() {
  if (stopped_) return;
  const std::vector<AudioAnchor> anchors = clock_.poll();
  if (!anchors.empty()) publish_timelines_();
  for (const AudioAnchor& a : anchors) on_anchor(a);
  const ServerTime now = server_now();
  const AudioClock::Reading heard = clock_.at(now);
  utterances_.report_heard(heard.utterance, heard.position, now);
  timer_.expires_after(poll_every_);
  timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) poll();
  });
}

void AnchorFeed::on_anchor(const AudioAnchor& a) {
  v1::Envelope m;
  *m.mutable_anchor() = to_proto(a);
  recent_.push_back(m.anchor());
  if (recent_.size() > protocol::kAnchorsForJoiners) recent_.pop_front();
  clients_.broadcast_to_displays(m);

  using Reason = AudioAnchor::Reason;
  switch (a.reason) {
    case Reason::started: utterances_.started(a.utterance, a.server_time); break;
    case Reason::ended: utterances_.end(a.utterance, v1::UtteranceEvent::FINISHED, a.server_time); break;
    case Reason::stopped: utterances_.end(a.utterance, v1::UtteranceEvent::CANCELLED, a.server_time); break;
    case Reason::paused:
    case Reason::resumed:
    case Reason::underrun:
    case Reason::recovered:
    case Reason::periodic: break;  // the position stands still or moves on: no event
  }
}

}  // namespace avspeech
