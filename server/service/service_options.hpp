#pragma once
// What avspeechd's options set in the speech service (docs/protocol.md section 11).
#include <chrono>
#include <cstddef>
#include <string>

#include "server/playback/click_track.hpp"
#include "server/service/token_guard.hpp"

namespace avspeech {

struct ServiceOptions {
  std::string name = "avspeechd";
  std::string token;                   // empty = none
  bool require_token_for_control = false;
  bool require_token_for_display = false;
  std::string default_voice;            // empty = eSpeak NG's default
  std::size_t max_text_bytes = 1 << 20;
  std::size_t max_queued_utterances = 64;
  // Clients at once that do not hold the token; those that do always get in (the server's
  // socket limit bounds them).
  std::size_t max_clients = 4096;
  TokenGuard::Options token_guard;
  std::chrono::milliseconds clock_poll{5};
  ClickTrackOptions calibration;  // the Calibrate request's clicks
};

}  // namespace avspeech
