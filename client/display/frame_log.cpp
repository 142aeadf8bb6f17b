#include "client/display/frame_log.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "client/core/frame_log_line.hpp"

namespace avspeech {

FrameLog::FrameLog(const std::string& path) : file_(std::fopen(path.c_str(), "w"), &std::fclose) {
  if (!file_) throw std::runtime_error("cannot create frame log " + path + ": " + std::strerror(errno));
}

void FrameLog::write(LocalTime seen, const SpeechView& view, const Frame& frame, int sample_rate,
                     bool flash) {
  std::fprintf(file_.get(), "%s\n", frame_log_line(seen, view, frame, sample_rate, flash).c_str());
  std::fflush(file_.get());
}

}  // namespace avspeech
