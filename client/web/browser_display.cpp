#include "client/web/browser_display.hpp"

#include <stdexcept>

#include "common/animation/face_text.hpp"

namespace avspeech::web {

BrowserDisplay::BrowserDisplay(std::string_view face_text, std::string_view motion)
    : face_(animation::face_parts_from_text(face_text), "face from the server"),
      motion_(animation::make_motion_model(motion, face_)),
      composer_(*motion_, expression_),
      painter_(display::look_of(face_)) {}

void BrowserDisplay::begin_chunk(SampleIndex begin, SampleIndex end, bool final) {
  staged_ = TimelineChunk{};
  staged_.begin = begin;
  staged_.end = end;
  staged_.final = final;
}

ChunkOutcome BrowserDisplay::add_staged_chunk(UtteranceId utterance, int sample_rate) {
  const ChunkOutcome outcome = model_.add_timeline(utterance, sample_rate, staged_);
  staged_ = TimelineChunk{};
  return outcome;
}

const Frame& BrowserDisplay::frame_at(LocalTime local, int width, int height) {
  // The view owns the timeline the frame points into, so both are kept until the next frame.
  view_ = model_.view(local);
  frame_ = composer_.compose(view_, static_cast<double>(to_ns(local)) * 1e-9);
  if (width > 0 && height > 0) paint(frame_.pose, width, height);
  return frame_;
}

const std::vector<std::uint8_t>& BrowserDisplay::paint_pose(const animation::Pose& pose, int width, int height) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("an image of no pixels");
  paint(pose, width, height);
  return pixels_;
}

void BrowserDisplay::paint(const animation::Pose& pose, int width, int height) {
  if (width != width_ || height != height_) {
    width_ = width;
    height_ = height;
    pixels_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4, 0);
  }
  // Nothing but the painter writes pixels_, so it only paints again what can have changed.
  painter_.paint_over_last({pixels_.data(), width * 4, width, height}, pose);
}

}  // namespace avspeech::web
