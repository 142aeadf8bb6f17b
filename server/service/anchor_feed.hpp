#pragma once
// The audio clock's news, polled on a timer on the network thread (the clock is never
// waited on): every anchor goes to every display, and the newest few to each display that
// joins; the anchors that start and end an utterance, and the words and marks its sound has
// reached, become its events.
#include <chrono>
#include <deque>
#include <functional>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/speech_engine/audio/audio_clock.hpp"
#include "server/service/clients.hpp"
#include "server/service/utterances.hpp"

namespace avspeech {

class AnchorFeed {
 public:
  // `publish_timelines`: sends the timeline chunks still waiting to go out. It runs before
  // any anchor is sent, since an anchor may tell of sound whose chunk waits behind it on
  // the network thread, and a display must have a sound's timeline before the sound.
  AnchorFeed(boost::asio::io_context& io, AudioClock& clock, Utterances& utterances, Clients& clients,
             std::chrono::milliseconds poll_every, std::function<void()> publish_timelines);

  void start();
  void stop();
  // The newest anchors, for a display that joins (it does not count against its queue).
  void send_recent(ClientLink& link) const;

 private:
  void poll();
  void on_anchor(const AudioAnchor& anchor);

  boost::asio::steady_timer timer_;
  AudioClock& clock_;
  Utterances& utterances_;
  Clients& clients_;
  std::chrono::milliseconds poll_every_;
  std::function<void()> publish_timelines_;
  std::deque<v1::AudioAnchor> recent_;
  bool stopped_ = false;
};

}  // namespace avspeech
