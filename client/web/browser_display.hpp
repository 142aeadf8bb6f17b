#pragma once
// The browser display's C++ half: the client core (DisplayModel, FrameComposer) and the
// face painter, fed by the page's JavaScript with what it parsed from the protocol's JSON
// messages, and asked on every requestAnimationFrame for the frame at an instant of the
// page's clock (performance.now()). The same code as the native display's, compiled to
// WebAssembly (browser_exports.cpp is its C interface); natively it is what the tests check.
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "client/core/display_model.hpp"
#include "client/core/expression_layer.hpp"
#include "client/core/frame_composer.hpp"
#include "client/display/face_painter.hpp"
#include "common/animation/face_model.hpp"
#include "common/animation/motion_model.hpp"

namespace avspeech::web {

class BrowserDisplay {
 public:
  // `face_text`: the face as avspeechd serves it (face_text.hpp); `motion`: a motion model's
  // name. Throws std::runtime_error / std::invalid_argument naming what is wrong.
  BrowserDisplay(std::string_view face_text, std::string_view motion);

  DisplayModel& model() { return model_; }
  const DisplayModel& model() const { return model_; }

  // A timeline chunk is given in pieces (the page cannot hand C++ a vector): begin, its
  // items, then add_staged_chunk().
  TimelineChunk& staged_chunk() { return staged_; }
  void begin_chunk(SampleIndex begin, SampleIndex end, bool final);
  ChunkOutcome add_staged_chunk(UtteranceId utterance, int sample_rate);

  // The frame seen at `local` (page clock), painted into a width × height RGBA image
  // (width or height 0: composed, not painted).
  const Frame& frame_at(LocalTime local, int width, int height);
  // The face for `pose` alone, painted at width × height (> 0) into the same image.
  const std::vector<std::uint8_t>& paint_pose(const animation::Pose& pose, int width, int height);

  const SpeechView& view() const { return view_; }
  const Frame& frame() const { return frame_; }
  const std::vector<std::uint8_t>& pixels() const { return pixels_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const display::FacePainter& painter() const { return painter_; }

 private:
  animation::FaceModel face_;
  std::unique_ptr<animation::MotionModel> motion_;
  ExpressionLayer expression_;
  FrameComposer composer_;
  display::FacePainter painter_;
  DisplayModel model_;
  TimelineChunk staged_;
  SpeechView view_;
  Frame frame_;
  void paint(const animation::Pose& pose, int width, int height);

  std::vector<std::uint8_t> pixels_;
  int width_ = 0, height_ = 0;
};

}  // namespace avspeech::web
