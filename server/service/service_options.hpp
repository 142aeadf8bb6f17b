#pragma once
// What avspeechd's options set in the speech service (docs/protocol.md section 11).
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "common/speech_engine/listen/audio_input_settings.hpp"
#include "common/speech_engine/playback/click_track.hpp"
#include "server/service/token_guard.hpp"
#include "common/speech_engine/stream/stream_rules.hpp"

namespace avspeech {

struct ListenData;

// Streamed speech (OpenStream): the limits that keep one streamer from hurting the others.
struct StreamOptions {
  StreamRules rules;                        // when to cut (data/speech/streaming.json)
  std::size_t max_unspoken_bytes = 64 * 1024;  // per stream, arrived and not yet spoken
  std::size_t max_fragment_bytes = 16 * 1024;  // per AppendStream
  std::size_t max_per_client = 4;           // open streams on one connection
  std::chrono::milliseconds idle_timeout{30'000};  // an open stream without a fragment this long ends
};

// Audio from elsewhere (OpenAudio): how it is played and read, and the limits per sender.
struct AudioOptions {
  AudioInputSettings input = shipped_audio_input_settings();  // look-ahead, buffers (data/speech/audio-input.json)
  std::size_t max_piece_bytes = 1 << 20;  // per OpenAudio, AppendAudio or CloseAudio
  std::size_t max_per_client = 2;         // open audio streams on one connection
  std::chrono::milliseconds idle_timeout{10'000};  // an open audio stream without a piece this long ends
  // Make a phone recognizer's decoder at start-up (a live capture will need one at once).
  bool prepare_recognizer = false;
  // The aligner's and the recognizer's data files, read at start-up (none: the shipped ones,
  // read when the service starts).
  std::shared_ptr<const ListenData> data;
};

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
  StreamOptions streams;
  AudioOptions audio;
  // In every welcome: the displays draw the face's life (head, gaze, blinks) from it, so all
  // of them move alike (avspeechd draws one at start unless --life-seed gives it).
  std::uint64_t life_seed = 0;
};

}  // namespace avspeech
