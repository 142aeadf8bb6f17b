#include "client/cli/audio_input.hpp"

#include <iostream>
#include <stdexcept>

#include "common/speech_engine/listen/wav_reader.hpp"

namespace avspeech::cli {

void add_audio_options(boost::program_options::options_description& description, AudioOptions& options,
                       const char* audio_help) {
  namespace po = boost::program_options;
  description.add_options()
      ("audio", po::value(&options.path), audio_help)
      ("audio-format", po::value(&options.format), "with --audio: the input is raw PCM of this format, "
       "RATE[:CHANNELS[:s16le|f32le]] (e.g. 16000 or 48000:2:f32le)")
      ("look-ahead", po::value(&options.look_ahead_ms), "with --audio: how long (ms, 100-2000) the audio is held back "
       "for its phonemes before it plays; shorter answers sooner, with lips decided on less of what follows "
       "(default: 300 with a transcript, 220 without)");
}

AudioInput::AudioInput(const std::string& path, const std::string& raw_format) {
  if (path == "-") {
    in_ = &std::cin;
    live_ = true;
  } else {
    file_ = std::make_unique<std::ifstream>(path, std::ios::binary);
    if (!*file_) throw std::runtime_error("cannot read " + path);
    in_ = file_.get();
  }
  if (!raw_format.empty()) {
    format_ = parse_pcm_format(raw_format);  // throws std::invalid_argument with the reason
    return;
  }
  try {
    const WavHeader header = read_wav_header(*in_);
    format_ = header.format;
    left_ = header.data_bytes;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error((path == "-" ? std::string("standard input") : path) + ": " + e.what() +
                             (path == "-" ? " (raw PCM needs --audio-format RATE[:CHANNELS[:s16le|f32le]])" : ""));
  }
}

std::string AudioInput::read(std::size_t bytes) {
  if (left_) bytes = static_cast<std::size_t>(std::min<std::uint64_t>(bytes, *left_));
  std::string out(bytes, '\0');
  in_->read(out.data(), static_cast<std::streamsize>(bytes));
  out.resize(static_cast<std::size_t>(in_->gcount()));
  if (left_) *left_ -= out.size();
  return out;
}

}  // namespace avspeech::cli
