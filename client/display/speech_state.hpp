#pragma once
// What the display knows about the server (a DisplayModel, client/core/), shared between
// the network thread, which writes it, and the frame loop, which takes a view of one
// instant out of it under one short lock and works with that view outside the lock. A
// timeline chunk that must go into a copy (a view still holds the timeline) is copied
// outside the lock too: the lock is only ever held for the model's own bookkeeping.
#include <chrono>
#include <mutex>

#include "avspeech/v1/protocol.pb.h"
#include "client/core/display_model.hpp"

namespace avspeech {

class SpeechState {
 public:
  explicit SpeechState(std::size_t kept_utterances = 8) : model_(kept_utterances) {}

  // Network thread.
  void on_connecting();
  void on_connected();  // welcomed
  void on_disconnected();
  void add_clock_sample(const ClockSample& sample);
  std::chrono::nanoseconds next_clock_interval() const;
  // Timelines, anchors and expressions (the model's rules); other messages are ignored.
  void on_message(const v1::Envelope& message);

  // Frame loop: what is known for the display's instant `local`, taken under the lock,
  // which it holds for no more than that. Copies no timeline.
  SpeechView view(LocalTime local) const;

 private:
  mutable std::mutex mutex_;
  DisplayModel model_;
};

}  // namespace avspeech
