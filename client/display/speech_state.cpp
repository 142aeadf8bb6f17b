#include "client/display/speech_state.hpp"

#include <stdexcept>

namespace avspeech {

void SpeechState::connected(std::int64_t now_ns) {
  std::lock_guard lock(mutex_);
  engine_.connected(now_ns);
}

void SpeechState::disconnected(std::int64_t now_ns) {
  std::lock_guard lock(mutex_);
  engine_.disconnected(now_ns);
}

SpeechState::Taken SpeechState::receive(std::string_view message, std::int64_t received_ns) {
  Taken taken;
  engine::Json parsed;
  try {
    parsed = engine::DisplayEngine::parse(message);  // outside the lock
  } catch (const std::invalid_argument& e) {
    taken.error = e.what();
    return taken;
  }
  std::lock_guard lock(mutex_);
  try {
    engine_.receive(parsed, received_ns);
  } catch (const std::invalid_argument& e) {
    taken.error = e.what();
  }
  taken.failed = !engine_.failure().empty();
  while (auto e = engine_.next_event()) taken.events.push_back(std::move(*e));
  return taken;
}

std::optional<std::string> SpeechState::take_outgoing(std::int64_t now_ns) {
  std::lock_guard lock(mutex_);
  return engine_.take_outgoing(now_ns);
}

std::int64_t SpeechState::next_wake_ns() const {
  std::lock_guard lock(mutex_);
  return engine_.next_wake_ns();
}

std::uint64_t SpeechState::request(const engine::Json& request) {
  std::lock_guard lock(mutex_);
  return engine_.request(request);
}

SpeechView SpeechState::view(LocalTime local) const {
  std::lock_guard lock(mutex_);
  return engine_.view(local);
}

}  // namespace avspeech
