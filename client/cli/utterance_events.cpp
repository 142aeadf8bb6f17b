#include "client/cli/utterance_events.hpp"

#include <iostream>

#include "client/cli/remote_options.hpp"

namespace avspeech::cli {

std::optional<int> follow_event(const v1::Envelope& e, std::uint64_t utterance) {
  if (!e.has_utterance_event() || e.utterance_event().utterance() != utterance) return std::nullopt;
  print(e);
  const auto& event = e.utterance_event();
  switch (event.kind()) {
    case v1::UtteranceEvent::FINISHED: return 0;
    case v1::UtteranceEvent::CANCELLED:
    case v1::UtteranceEvent::FAILED:
      std::cerr << "avspeech: utterance " << utterance << " was "
                << (event.kind() == v1::UtteranceEvent::CANCELLED ? "cancelled" : "not spoken: it failed")
                << (event.message().empty() ? "" : ": " + event.message()) << "\n";
      return 1;
    default: return std::nullopt;
  }
}

int wait_until_heard(ServerConnection& connection, std::uint64_t utterance, const std::vector<v1::Envelope>& early) {
  for (const auto& e : early)
    if (auto done = follow_event(e, utterance)) return *done;
  for (;;) {
    // Speech can be long: wait as long as events keep the connection alive.
    const auto message = connection.receive(std::chrono::hours(24));
    if (!message) return 1;
    if (auto done = follow_event(*message, utterance)) return *done;
  }
}

int refused(const v1::Envelope& answer) {
  if (answer.has_error())
    std::cerr << "avspeech: the server refused: " << v1::ErrorCode_Name(answer.error().code()) << ": "
              << answer.error().message() << "\n";
  return 1;
}

}  // namespace avspeech::cli
