#pragma once
// What a display knows of the server, as a plain state machine: the clock estimate, the
// audio clock's anchors, the timelines of recent utterances and the server's expression,
// and what is heard at any instant of the display's own clock. No threads, sockets or
// protobuf: the native display's network thread, the benchmarks' light displays and the
// browser display (through WebAssembly) all feed it, so the rules a display follows are
// written once, here (docs/protocol.md section 7, "the display's rules").
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <variant>

#include "common/animation/face_model.hpp"
#include "common/audio_anchor.hpp"
#include "common/clock_options.hpp"
#include "common/timeline.hpp"

namespace avspeech {

enum class ConnectionState { connecting, connected, disconnected };

// One instant as a frame sees it.
// Where the person the face looks at is, from the face (degrees, its own left and up
// positive): straight ahead unless a look request said otherwise.
struct LookTarget {
  double yaw_deg = 0, pitch_deg = 0;
  friend bool operator==(const LookTarget&, const LookTarget&) = default;
};

struct SpeechView {
  ConnectionState connection = ConnectionState::connecting;
  bool clock_ready = false;
  std::int64_t server_ns = 0;  // server time at the instant asked for (an estimate, for a local instant)
  std::int64_t error_bound_ns = 0;
  std::int64_t offset_ns = 0;  // server - local clock: any size where their epochs differ (a browser page's)
  // How far offset_ns has moved since the estimate first settled on this connection (its
  // bound within the clock's settled bound, or the connection's first burst of exchanges in,
  // on a network too jittery for that bound): drift and corrections, meaningful on every host.
  bool clock_settled = false;
  std::int64_t offset_moved_ns = 0;
  std::int64_t round_trip_ns = 0;
  AudioReading reading;  // what is heard then
  // The timeline of reading.utterance, if known. Shared: a view taken out of a lock stays
  // valid after chunks arrive (the model replaces, never changes, a timeline it handed out).
  std::shared_ptr<const UtteranceTimeline> timeline;
  EmotionSetting expression;  // as the server last set it (SetExpression)
  std::uint64_t life_seed = 0;  // the server's (its welcome): every display's head, gaze and blinks agree
  LookTarget look;              // as the server last set it (Look)
};

// What became of a timeline chunk (for logs and tests).
enum class ChunkOutcome {
  started,   // the first chunk of a new utterance, or a late joiner's whole timeline
  extended,  // it continued the timeline
  repeated,  // it covered only samples already known: ignored
  gap,       // it began after the end of what is known (a chunk was missed): ignored
  invalid,   // it does not fit the model (unsorted, overlapping items): ignored
};

class DisplayModel {
 public:
  explicit DisplayModel(std::size_t kept_utterances = 8, ClockEstimator::Options clock = shipped_clock_options());

  void on_connecting();
  // A (re)started server has new utterances and a new audio clock: the old ones go.
  void on_connected();
  // Nothing is heard from a server we cannot hear from: the face rests.
  void on_disconnected();
  ConnectionState connection() const { return connection_; }

  void add_clock_sample(const ClockSample& sample);
  std::chrono::nanoseconds next_clock_interval() const { return clock_.next_interval(); }
  const ClockEstimator& clock() const { return clock_; }

  void add_anchor(const AudioAnchor& anchor);
  // The timeline rules (docs/protocol.md, section 7.1): an unknown utterance starts with a
  // chunk that begins at 0 (a late joiner's whole-so-far timeline, or the first chunk), and
  // a chunk of it that begins later is a gap; a chunk that begins at or before the known end
  // and reaches beyond it contributes what starts at or after that end; one that reaches no
  // further is a repeat (unless it is the final chunk ending exactly there: it closes the
  // timeline); one that begins after the known end is a gap, ignored, keeping what is known.
  // Only the `kept_utterances` newest (highest) utterance ids are kept.
  ChunkOutcome add_timeline(UtteranceId utterance, int sample_rate, const TimelineChunk& chunk);

  // The same in two steps, for a caller that guards the model with a lock its frames take
  // views under: a timeline a view still holds is extended in a copy, and that copy can be
  // made outside the lock. begin_timeline() (under the lock) applies the chunk at once
  // when it can and returns the outcome; otherwise it returns the extension to build().
  struct Extension {
    UtteranceId utterance = 0;
    std::shared_ptr<const UtteranceTimeline> base;  // the timeline as the view holds it
    TimelineChunk part;                             // what is new in the chunk
    std::shared_ptr<UtteranceTimeline> extended;    // base + part, once built
  };
  std::variant<ChunkOutcome, Extension> begin_timeline(UtteranceId utterance, int sample_rate,
                                                       const TimelineChunk& chunk);
  static ChunkOutcome build(Extension& extension);  // no lock needed
  void finish_timeline(Extension extension);        // under the lock again
  void set_expression(EmotionSetting expression) { expression_ = expression; }
  void set_life_seed(std::uint64_t seed) { life_seed_ = seed; }
  void set_look(LookTarget look) { look_ = look; }

  // What is heard at the display's own instant `local`, through the clock estimate.
  SpeechView view(LocalTime local) const;
  // What is heard at server time `t` by the anchor and timeline rules alone (no clock: the
  // clock fields stay 0). view() is this at the estimate's server time.
  SpeechView heard_at(ServerTime t) const;
  std::shared_ptr<const UtteranceTimeline> timeline(UtteranceId utterance) const;

 private:
  std::size_t kept_utterances_;
  ConnectionState connection_ = ConnectionState::connecting;
  ClockEstimator clock_;
  std::int64_t settled_bound_ns_;
  int settle_samples_;                             // or this many samples on the connection
  int samples_on_connection_ = 0;
  std::optional<std::int64_t> settled_offset_ns_;  // offset when the estimate first settled
  AnchorHistory anchors_;
  std::map<UtteranceId, std::shared_ptr<const UtteranceTimeline>> timelines_;
  EmotionSetting expression_;
  std::uint64_t life_seed_ = 0;
  LookTarget look_;
};

}  // namespace avspeech
