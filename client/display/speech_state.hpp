#pragma once
// What a display knows about the server: its clock estimate, the recent anchors, the
// timelines of recent utterances and the expression. The network thread writes it; the
// frame loop takes a view of one instant out of it under one short lock, and works with
// that view outside the lock.
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "avspeech/v1/protocol.pb.h"
#include "common/audio_anchor.hpp"
#include "common/clock_estimator.hpp"
#include "common/timeline.hpp"

namespace avspeech {

enum class ConnectionState { connecting, connected, disconnected };

struct Expression {
  v1::Emotion emotion = v1::EMOTION_NEUTRAL;
  double intensity = 0;  // 0..1
};

// One instant as the frame loop sees it.
struct SpeechView {
  ConnectionState connection = ConnectionState::connecting;
  bool clock_ready = false;
  std::int64_t server_ns = 0;       // the estimate of server time at the instant asked for
  std::int64_t error_bound_ns = 0;
  std::int64_t offset_ns = 0;
  std::int64_t round_trip_ns = 0;
  AudioReading reading;             // what is heard then
  // Of reading.utterance, if known; it does not change while the view holds it (a chunk that
  // arrives meanwhile goes into a copy).
  std::shared_ptr<const UtteranceTimeline> timeline;
  Expression expression;
};

class SpeechState {
 public:
  explicit SpeechState(std::size_t kept_utterances = 8) : kept_utterances_(kept_utterances) {}

  // Network thread.
  void on_connecting();
  void on_connected(const v1::Welcome& welcome);
  void on_disconnected();
  void add_clock_sample(const ClockSample& sample);
  std::chrono::nanoseconds next_clock_interval() const;
  void on_message(const v1::Envelope& message);  // timeline, anchor, expression; others ignored

  // Frame loop: what is known for the local steady time `local_ns`, taken under the lock,
  // which it holds for no more than that. Copies no timeline.
  SpeechView view(std::int64_t local_ns) const;

 private:
  // A timeline and how many views hold it: the network thread appends to it in place only
  // while none does (views are lent under the lock, returned with a release that the
  // append's acquire sees), and otherwise to a copy, made outside the lock, that takes its
  // place.
  struct Lent {
    explicit Lent(UtteranceTimeline t) : timeline(std::move(t)) {}
    UtteranceTimeline timeline;
    std::atomic<int> views{0};
  };
  static std::shared_ptr<const UtteranceTimeline> lend(const std::shared_ptr<Lent>& lent);
  void on_timeline(const v1::TimelineChunk& chunk);

  mutable std::mutex mutex_;
  std::size_t kept_utterances_;
  ConnectionState connection_ = ConnectionState::connecting;
  ClockEstimator clock_;
  AnchorHistory anchors_;
  std::map<UtteranceId, std::shared_ptr<Lent>> timelines_;
  Expression expression_;
};

}  // namespace avspeech
