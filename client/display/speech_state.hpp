#pragma once
// What the display knows about the server: the display engine (client/engine/: the
// protocol's rules, the display model, the frame composer), shared between the network
// thread, which feeds it messages, and the frame loop, which takes a view of one instant out
// of it under one short lock and composes the frame from that view outside the lock (the
// composer is immutable). Messages are parsed outside the lock too.
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "client/engine/display_engine.hpp"

namespace avspeech {

class SpeechState {
 public:
  SpeechState(animation::FaceModel face, const engine::EngineConfig& config) : engine_(std::move(face), config) {}

  // Network thread.
  void connected(std::int64_t now_ns);
  void disconnected(std::int64_t now_ns);
  struct Taken {
    std::string error;  // why the message was refused; empty when it was taken
    bool failed = false;  // the connection failed (a refusal, a client's message): close it
    std::vector<engine::Json> events;  // the engine's news it brought (welcome, answers, anchors...)
  };
  Taken receive(std::string_view message, std::int64_t received_ns);
  std::optional<std::string> take_outgoing(std::int64_t now_ns);
  std::int64_t next_wake_ns() const;
  std::uint64_t request(const engine::Json& request);

  // Frame loop: what is known for the display's instant `local`, taken under the lock,
  // which it holds for no more than that. Copies no timeline.
  SpeechView view(LocalTime local) const;
  const FrameComposer& composer() const { return engine_.composer(); }
  const animation::FaceModel& face() const { return engine_.face(); }

 private:
  mutable std::mutex mutex_;
  engine::DisplayEngine engine_;
};

}  // namespace avspeech
