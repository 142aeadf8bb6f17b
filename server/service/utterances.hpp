#pragma once
// The utterances the server knows of, from the request that queued them until their last
// sample is heard: each one's timeline (what a display that joins gets whole), how far its
// words and marks have been reported, and its events (docs/protocol.md section 8), sent to
// the client that asked for it and to the subscribers, each when its sound is heard.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/timeline.hpp"
#include "server/service/clients.hpp"

namespace avspeech {

// Where an utterance's events go besides the subscribers: to the client that asked for it,
// naming its request.
struct UtteranceOrigin {
  std::uint64_t request_id = 0;
  std::uint64_t owner = 0;  // the asking client's link id
};

struct Utterance {
  UtteranceId id = 0;
  UtteranceOrigin origin;
  UtteranceTimeline timeline;
  bool synthesized = false;
  bool started = false;
  ServerTime started_at{};  // its STARTED's time
  bool ended = false;      // its end event is out; kept until its last sample is heard
  bool cancelled = false;  // by stop or interrupt: no longer playing or queued, whatever the clock says yet
  std::size_t next_word = 0;  // the first word not yet reported
  std::size_t next_mark = 0;
  // What its end event says when nothing went wrong: how it went (audio from elsewhere: where
  // its lips came from, whether the transcript matched).
  std::string notes{};

  // Synthesizing, queued or playing, and not cancelled.
  bool live() const { return !ended && !cancelled; }
};

class Utterances {
 public:
  Utterances(boost::asio::io_context& io, Clients& clients);

  Utterance& add(UtteranceId id, UtteranceOrigin origin, int sample_rate);
  Utterance* find(UtteranceId id);
  const Utterance* find(UtteranceId id) const;
  const std::map<UtteranceId, Utterance>& all() const { return utterances_; }
  std::size_t live() const;
  // Waiting for their turn: live, not started, and not `current` (the one at the DAC).
  std::uint32_t waiting(UtteranceId current) const;

  // Stop or interrupt: none of them is playing or queued any more. Those fully synthesized
  // but not yet heard are dropped by the sink's flush without an anchor, so they end here
  // (CANCELLED); those still synthesizing end when the engine reports them.
  void cancel_all();
  // The same for one of them (a Stop that names it); false when it is unknown or over.
  bool cancel(UtteranceId id);

  // STARTED, sent when `at` (its first sample's DAC time) comes.
  void started(UtteranceId id, ServerTime at);
  // Its one end event (FINISHED, CANCELLED or FAILED), sent when `at` comes; FINISHED after
  // the words and marks not reported yet, at the same instant. Displays keep
  // their own copy of the timeline; the server forgets it once it is over, but not before
  // `at`, so that a display joining in the output latency before the end still gets the
  // timeline of what it is about to hear.
  void end(UtteranceId id, v1::UtteranceEvent::Kind kind, ServerTime at, const std::string& message = {});
  // A WORD or MARK event for each of the utterance's words and marks heard by `position`
  // (and not reported yet), stamped `now`, and never before its STARTED.
  void report_heard(UtteranceId id, double position, ServerTime now);

  // The service is stopping: events still waiting for their time are not sent.
  void stop();

 private:
  // The utterance an event is about, kept apart from its record: the record may be
  // forgotten before a delayed event goes out.
  struct EventAddress {
    UtteranceId utterance = 0;
    UtteranceOrigin origin;
  };
  enum class Audience { owner_and_subscribers, subscribers, word_subscribers };
  using EmitEvent = std::function<void(v1::UtteranceEvent, Audience)>;
  // The WORD and MARK events of `u` heard by `position` (all that are left without one) and
  // not reported yet, in text order, handed to `emit`.
  void report_words_and_marks(Utterance& u, std::optional<double> position, const EmitEvent& emit);
  void send_at(ServerTime at, const EventAddress& to, v1::UtteranceEvent event,
               Audience audience = Audience::owner_and_subscribers);
  void send_due();
  void wait_for_next();
  void send(const EventAddress& to, v1::UtteranceEvent event, Audience audience);

  struct Timed {
    EventAddress to;
    v1::UtteranceEvent event;
    Audience audience;
  };

  boost::asio::io_context& io_;
  Clients& clients_;
  std::map<UtteranceId, Utterance> utterances_;
  // Events waiting for their time, in time order and, at one time, in the order they were
  // given (one utterance's end and the next one's start share an instant): one timer for
  // all, since timers of equal expiry fire in no set order.
  std::multimap<ServerTime, Timed> timed_;
  boost::asio::steady_timer timer_;
  bool stopped_ = false;
};

}  // namespace avspeech
