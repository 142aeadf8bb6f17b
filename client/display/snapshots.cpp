#include "client/display/snapshots.hpp"

#include <filesystem>

namespace avspeech::display {

PositionSnapshots::PositionSnapshots(std::vector<Snapshot> wanted, int width, int height, FaceLook look)
    : wanted_(std::move(wanted)), width_(width), height_(height), look_(look) {}

void PositionSnapshots::take(const FrameComposer& composer, const Frame& frame, const SpeechView& view,
                             double local_seconds) {
  if (!frame.timeline || frame.utterance == 0) return;
  for (auto it = wanted_.begin(); it != wanted_.end();) {
    const SampleIndex at = ms_to_samples(it->audio_ms, frame.timeline->sample_rate());
    if (frame.position < at) {
      ++it;
      continue;
    }
    const Frame shot = composer.compose_at(frame.timeline, at, view.expression, local_seconds);
    if (!offscreen_) offscreen_ = std::make_unique<OffscreenFace>(width_, height_, look_);
    offscreen_->render(shot.pose);
    offscreen_->save_png(it->path);
    it = wanted_.erase(it);
  }
}

PeriodicSnapshots::PeriodicSnapshots(std::string dir, Clock::time_point start) : dir_(std::move(dir)), next_(start) {
  if (!dir_.empty()) std::filesystem::create_directories(dir_);
}

void PeriodicSnapshots::take(Screen& screen, Clock::time_point now, double seconds) {
  if (dir_.empty() || now < next_) return;
  screen.save_png(dir_ + "/frame-" + std::to_string(static_cast<int>(seconds)) + ".png");
  next_ = now + kPeriod;
}

}  // namespace avspeech::display
