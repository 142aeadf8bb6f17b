#pragma once
// A sink that writes a 16-bit mono WAV file as fast as samples arrive, for offline use.
// Its clock runs in "file time": sample n of the file is heard n / rate seconds after
// the sink was opened, as if the file were played from then on.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "common/speech_engine/audio/audio_sink.hpp"

namespace avspeech {

class WavFileSink final : public AudioSink {
 public:
  WavFileSink(const std::filesystem::path& path, int sample_rate);  // throws if it cannot create the file
  ~WavFileSink() override;  // finalises the header

  std::string description() const override;
  std::size_t write(std::span<const std::int16_t> samples) override;
  // Writes the header for the samples so far and closes the file; later writes fail.
  void close();
  std::int64_t frames_written() const { return frames_; }

 private:
  void pump();

  std::filesystem::path path_;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  ServerTime opened_;
  std::int64_t frames_ = 0;
  std::vector<std::int16_t> buffer_;
};

}  // namespace avspeech
