#pragma once
// Where `avspeech say --audio` and `avspeech render --audio` read their audio: a WAV file, or
// standard input ("-") carrying a WAV stream or raw PCM in the format --audio-format states.
#include <fstream>
#include <istream>
#include <memory>
#include <optional>
#include <string>

#include <boost/program_options.hpp>

#include "common/speech_engine/listen/pcm_format.hpp"

namespace avspeech::cli {

// The audio options `say` and `render` both take.
struct AudioOptions {
  std::string path;          // --audio: a WAV file, or - for standard input
  std::string format;        // --audio-format: raw PCM's, RATE[:CHANNELS[:s16le|f32le]]
  unsigned look_ahead_ms = 0;  // --look-ahead: OpenAudio.look_ahead_ms (0: the server's default)
};
void add_audio_options(boost::program_options::options_description& description, AudioOptions& options,
                       const char* audio_help);

class AudioInput {
 public:
  // Throws std::runtime_error when the file cannot be read or its header is bad, or raw PCM
  // comes without a format. `raw_format`: --audio-format, for raw PCM ("" = a WAV file).
  AudioInput(const std::string& path, const std::string& raw_format);

  const PcmFormat& format() const { return format_; }
  // Up to `bytes` of samples (fewer at the end, or from a pipe); empty at the end.
  std::string read(std::size_t bytes);
  // Whether the audio arrives as it is made (a pipe), so that pieces are sent small and at once.
  bool live() const { return live_; }

 private:
  std::unique_ptr<std::ifstream> file_;
  std::istream* in_ = nullptr;
  PcmFormat format_;
  std::optional<std::uint64_t> left_;  // bytes of samples still to come, when the header says
  bool live_ = false;
};

}  // namespace avspeech::cli
