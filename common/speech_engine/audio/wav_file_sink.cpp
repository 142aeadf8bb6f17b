#include "common/speech_engine/audio/wav_file_sink.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace avspeech {
namespace {

void put_u32(std::array<unsigned char, 44>& h, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) h[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(v >> (8 * i));
}
void put_u16(std::array<unsigned char, 44>& h, std::size_t at, std::uint16_t v) {
  h[at] = static_cast<unsigned char>(v);
  h[at + 1] = static_cast<unsigned char>(v >> 8);
}

std::array<unsigned char, 44> wav_header(int sample_rate, std::uint32_t frames) {
  std::array<unsigned char, 44> h{};
  std::memcpy(h.data(), "RIFF", 4);
  put_u32(h, 4, 36 + frames * 2);
  std::memcpy(h.data() + 8, "WAVEfmt ", 8);
  put_u32(h, 16, 16);
  put_u16(h, 20, 1);  // PCM
  put_u16(h, 22, 1);  // mono
  put_u32(h, 24, static_cast<std::uint32_t>(sample_rate));
  put_u32(h, 28, static_cast<std::uint32_t>(sample_rate) * 2);
  put_u16(h, 32, 2);
  put_u16(h, 34, 16);
  std::memcpy(h.data() + 36, "data", 4);
  put_u32(h, 40, frames * 2);
  return h;
}

}  // namespace

WavFileSink::WavFileSink(const std::filesystem::path& path, int sample_rate)
    : AudioSink(sample_rate, 1 << 14), path_(path), file_(std::fopen(path.c_str(), "wb"), &std::fclose),
      opened_(server_now()), buffer_(1 << 14) {
  if (!file_) throw std::runtime_error("cannot create " + path.string() + ": " + std::strerror(errno));
  const auto header = wav_header(sample_rate, 0);
  std::fwrite(header.data(), 1, header.size(), file_.get());
}

WavFileSink::~WavFileSink() { close(); }

std::string WavFileSink::description() const { return "WAV file " + path_.string(); }

std::size_t WavFileSink::write(std::span<const std::int16_t> samples) {
  if (!file_) throw std::runtime_error("WAV file " + path_.string() + " is closed");
  std::size_t taken = 0;
  while (taken < samples.size()) {
    taken += AudioSink::write(samples.subspan(taken));
    pump();
  }
  return taken;
}

void WavFileSink::pump() {
  const double frame_ns = 1e9 / sample_rate();
  while (queued() > 0) {
    const std::size_t n = std::min(queued(), buffer_.size());
    const auto dac = to_ns(opened_) + std::llround(static_cast<double>(frames_) * frame_ns);
    renderer().render(std::span(buffer_.data(), n), dac, frame_ns);
    // Little-endian hosts only (x86, ARM): samples are written as they are in memory.
    if (std::fwrite(buffer_.data(), sizeof(std::int16_t), n, file_.get()) != n)
      throw std::runtime_error("writing " + path_.string() + " failed");
    frames_ += static_cast<std::int64_t>(n);
  }
}

void WavFileSink::close() {
  if (!file_) return;
  const auto header = wav_header(sample_rate(), static_cast<std::uint32_t>(frames_));
  std::fseek(file_.get(), 0, SEEK_SET);
  std::fwrite(header.data(), 1, header.size(), file_.get());
  file_.reset();
}

}  // namespace avspeech
