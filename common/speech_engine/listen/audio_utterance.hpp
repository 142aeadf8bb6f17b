#pragma once
// An utterance of audio from elsewhere, played by the speech engine in its turn like speech: the
// audio arrives through an AudioStream, a finder works out its phonemes (alignment to its
// transcript, phone recognition, or the loudness alone), the timeline builder makes chunks of
// them, and each chunk goes to the consumer before the audio it covers.
//
// The look-ahead: the first sample plays only once look_ahead of audio has arrived, so the
// finder has that long to settle each sample before it is due. If it has not settled the next
// samples when the sink is about to run dry, those samples get their phonemes from the loudness
// and the finder skips them: the lips coarsen for a moment, the sound is never delayed.
#include <memory>
#include <optional>
#include <string>

#include "common/speech_engine/listen/audio_input_settings.hpp"
#include "common/speech_engine/listen/audio_stream.hpp"
#include "common/speech_engine/listen/decoder_pool.hpp"
#include "common/speech_engine/listen/listen_data.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech {

// Which finder an utterance's phonemes come from.
enum class LipSource : std::uint8_t { transcript, recognition, loudness };
std::string_view lip_source_name(LipSource source);

// Whether phone recognition knows the language of a voice (a name, identifier or language code,
// as Speak.voice; empty: the default, English): it has a US English model only.
bool recognizer_knows_language(const std::string& voice);

// How long an utterance's audio is held back before its first sample plays: the one asked
// for, or the settings' for where its lips come from.
std::chrono::milliseconds look_ahead_for(const AudioInputSettings& settings, LipSource source,
                                         std::optional<std::chrono::milliseconds> asked);

struct AudioUtteranceOptions {
  std::shared_ptr<AudioStream> stream;
  // The words spoken, with the voice and prosody eSpeak NG renders them in for the alignment
  // (its language is the audio's); none: recognition.
  std::optional<SpeechRequest> transcript;
  AudioInputSettings settings = shipped_audio_input_settings();
  // The look-ahead asked for (OpenAudio.look_ahead_ms, within the settings' requested range);
  // none: the settings' by lip source. Offline it still sets the finder's hold.
  std::optional<std::chrono::milliseconds> look_ahead;
  // false for offline analysis (nothing plays, so nothing is ever due): the finder is never
  // overtaken and the audio is not held back.
  bool paced_by_playback = true;
  // Phone recognition knows US English only: other languages without a transcript get the
  // loudness alone.
  bool recognizer_language = true;
  // Where phone recognition borrows its decoder (none: it makes its own, 60-130 ms).
  std::shared_ptr<DecoderPool> decoders;
  // The aligner's and the recognizer's data, read at start-up (required).
  std::shared_ptr<const ListenData> data;
};

class AudioUtterance final : public EngineTask {
 public:
  explicit AudioUtterance(AudioUtteranceOptions options);

  SynthesisOutcome run(EngineThreadTools& tools, UtteranceId id, UtteranceConsumer& consumer,
                       const std::atomic<bool>& cancelled) override;

 private:
  struct Finder;
  Finder make_finder(EngineThreadTools& tools) const;
  // The finder's hold, at `rate`: the look-ahead (the one asked for, or the finder's default)
  // less its lead, so that what it settles reaches the sink with low_water to spare.
  SampleIndex finder_hold(std::chrono::milliseconds default_look_ahead, std::chrono::milliseconds lead, int rate) const;

  AudioUtteranceOptions options_;
};

}  // namespace avspeech
