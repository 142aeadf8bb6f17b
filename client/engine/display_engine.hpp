#pragma once
// One display's engine, for every display (the C interface, avspeech_engine.h, wraps it for
// the browser's WebAssembly and Python; avspeech-display uses it in C++): the protocol's
// rules for a display over its JSON form (hello, refusal, the clock exchange), the messages
// into the display model (protocol_json.hpp, the one mapping), and what a frame shows
// (FrameComposer over the face's motion and expression). Fed with whole messages and the
// instants they arrived; asked for what to send and for the view at an instant. No socket,
// thread or clock of its own, and not thread-safe: a host with threads holds a lock around
// it (the frame composer it hands out is immutable and may be used outside that lock).
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "client/core/clock_exchange.hpp"
#include "client/core/display_model.hpp"
#include "client/core/frame_composer.hpp"
#include "client/engine/engine_config.hpp"
#include "client/engine/protocol_json.hpp"
#include "common/animation/face_model.hpp"
#include "common/animation/motion_model.hpp"

namespace avspeech::engine {

class DisplayEngine {
 public:
  // Throws std::invalid_argument / std::runtime_error for an unknown motion model.
  DisplayEngine(animation::FaceModel face, const EngineConfig& config);
  DisplayEngine(const DisplayEngine&) = delete;
  DisplayEngine& operator=(const DisplayEngine&) = delete;

  void connected(std::int64_t now_ns);
  void disconnected(std::int64_t now_ns);

  // A message parsed (no state is touched: a host with a lock parses outside it).
  static Json parse(std::string_view message);
  // A message as received at `received_ns`. Throws std::invalid_argument when it is refused
  // (nothing changes then, except that a refusal of the hello or a client's message fails
  // the connection: every later message is refused until connected()).
  void receive(const Json& message, std::int64_t received_ns);
  void receive(std::string_view message, std::int64_t received_ns) { receive(parse(message), received_ns); }

  // The next message to send, with a clock request stamped `now_ns`; none when nothing is due.
  std::optional<std::string> take_outgoing(std::int64_t now_ns);
  // The same in two steps: the next message (nullptr: none), which stays next until popped.
  const std::string* peek_outgoing(std::int64_t now_ns);
  void pop_outgoing() { if (!outgoing_.empty()) outgoing_.pop_front(); }
  // When take_outgoing() next has something: INT64_MIN when it has now, INT64_MAX when never.
  std::int64_t next_wake_ns() const;
  // A request (its JSON without the id) queued with a fresh id; returns the id.
  std::uint64_t request(const Json& request);

  // The connection's news, oldest first (avspeech_engine.h, avs_engine_next_event).
  std::optional<Json> next_event();
  // What became of the last timeline chunk received; none if the last message was another.
  std::optional<ChunkOutcome> last_chunk_outcome() const { return last_outcome_; }
  // Why the connection failed (a refusal, a client's message); empty while it has not.
  const std::string& failure() const { return failure_; }
  bool welcomed() const { return welcomed_; }

  SpeechView view(LocalTime local) const { return model_.view(local); }
  SpeechView heard_at(ServerTime t) const { return model_.heard_at(t); }
  const DisplayModel& model() const { return model_; }
  const FrameComposer& composer() const { return composer_; }
  const animation::FaceModel& face() const { return face_; }
  int sample_rate() const { return sample_rate_; }  // the welcome's

 private:
  void on_welcome(const Json& welcome);
  void event(Json news);

  animation::FaceModel face_;
  std::unique_ptr<animation::MotionModel> motion_;
  FrameComposer composer_;
  DisplayModel model_;
  ClockExchange clock_;
  std::string role_, name_, token_;
  std::deque<std::string> outgoing_;
  std::deque<Json> events_;
  std::optional<ChunkOutcome> last_outcome_;
  std::uint64_t next_request_id_ = 1;
  bool welcomed_ = false;
  std::string failure_;
  int sample_rate_ = 0;
};

// The name of a chunk's outcome ("started", "extended", "repeated", "gap", "invalid").
const char* outcome_name(ChunkOutcome outcome);

}  // namespace avspeech::engine
