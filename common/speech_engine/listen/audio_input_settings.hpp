#pragma once
// How the server plays audio from elsewhere and finds its phonemes: data/speech/audio-input.json,
// compiled in (its note gives each value's reason).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace avspeech {

struct LoudnessSettings {
  double frame_ms = 0;
  double silence_db = 0;
  double rest_below_peak_db = 0;
  double open_below_peak_db = 0;
  double min_run_ms = 0;
};

// Live capture (avspeechd --input-device, server/live/): how the captured sound is cut into
// utterances by its level, and how it is carried to the speech service.
struct LiveInputSettings {
  std::chrono::milliseconds look_ahead{0};     // asked for by live utterances; 0: the default
  std::chrono::milliseconds frame{0};          // the level is measured over frames this long
  double onset_db = 0;                         // a frame at least this loud (dBFS) is voice
  double release_db = 0;                       // inside an utterance, a frame below this is silence
  std::chrono::milliseconds onset{0};          // voice this long opens an utterance
  std::chrono::milliseconds pre_roll{0};       // audio from before the onset that it starts with
  std::chrono::milliseconds hangover{0};       // silence this long closes it
  std::chrono::milliseconds max_utterance{0};  // an utterance this long is closed and the next opened
  std::chrono::milliseconds piece{0};          // audio sent per AppendAudio
  std::chrono::milliseconds drain_period{0};   // how often the capture is read
  std::chrono::milliseconds capture_buffer{0}; // between the capture callback and the reader
  std::chrono::milliseconds capture_latency{0};  // suggested to the device; 0: its default low latency
};

struct AudioInputSettings {
  // How long the first sample waits, by where the lips come from: each finder's own hold
  // (TranscriptAligner::look_ahead(), the recognizer's lag, the loudness's smoothing) and a margin.
  std::chrono::milliseconds look_ahead_transcript{0};
  std::chrono::milliseconds look_ahead_recognition{0};
  std::chrono::milliseconds look_ahead_loudness{0};
  // A client may ask for another look-ahead within these (OpenAudio.look_ahead_ms).
  std::chrono::milliseconds requested_look_ahead_min{0};
  std::chrono::milliseconds requested_look_ahead_max{0};
  // With another look-ahead, a finder's hold is that look-ahead less its lead (its own lag
  // and the margin), at least min_finder_hold.
  std::chrono::milliseconds finder_lead_transcript{0};
  std::chrono::milliseconds finder_lead_recognition{0};
  std::chrono::milliseconds min_finder_hold{0};
  std::chrono::milliseconds low_water{0};
  std::chrono::milliseconds forced_step{0};
  std::chrono::milliseconds take_wait{0};
  std::chrono::milliseconds max_buffered{0};
  std::chrono::milliseconds max_total{0};
  LoudnessSettings loudness;
  LiveInputSettings live;
};

const AudioInputSettings& shipped_audio_input_settings();

// Why a look-ahead a client asked for (OpenAudio.look_ahead_ms, --look-ahead) cannot be had,
// or nothing when it is within the settings' range.
std::optional<std::string> look_ahead_problem(const AudioInputSettings& settings, std::uint64_t asked_ms);

}  // namespace avspeech
