#include "client/display/frame_loop.hpp"

#include <cmath>
#include <cstdio>

namespace avspeech::display {
namespace {

std::unique_ptr<TextOverlay> open_overlay(const std::string& font, Logger& log) {
  try {
    return std::make_unique<TextOverlay>(font);
  } catch (const std::exception& e) {
    log.warn(std::string("no captions or status line: ") + e.what());
    return nullptr;
  }
}

}  // namespace

FrameLoop::FrameLoop(const DisplayOptions& o, const FaceLook& look, const FrameComposer& composer,
                     const SpeechState& state, Screen& screen, Logger& log)
    : o_(o),
      composer_(composer),
      state_(state),
      screen_(screen),
      log_(log),
      start_(Clock::now()),
      pacer_(o.fps, screen.vsync_paces_frames(), o.simulate_stalls, o.seed, start_),
      fps_(start_),
      latency_(o.display_latency_ms, static_cast<double>(pacer_.period().count()) / 1e6),
      keys_({.status = o.status, .captions = o.captions, .lipreading = o.lipreading}, o.calibrate),
      flash_rule_(std::chrono::nanoseconds(std::llround(o.flash_ms * 1e6))),
      frame_log_(o.frame_log.empty() ? nullptr : std::make_unique<FrameLog>(o.frame_log)),
      position_snapshots_(o.snapshots, o.width, o.height, look),
      periodic_snapshots_(o.snapshot_every, start_),
      overlay_(open_overlay(o.font, log)) {
  if (o.calibrate)
    log.info(std::string("calibration mode: the screen flashes white on each click; ") +
             (o.token.empty() ? "waiting for clicks from `avspeech calibrate`" : "asking the server for clicks") +
             "; Up/Down change the display latency by 5 ms");
}

void FrameLoop::run() {
  while (frame()) {
  }
}

bool FrameLoop::any_text() const {
  const ShownOverlays& s = keys_.shown();
  return overlay_ && (s.status || s.captions || s.lipreading || o_.calibrate);
}

bool FrameLoop::frame() {
  if (!screen_.headless() && !keys_.poll(screen_, latency_, log_)) return false;
  const auto now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - start_).count();
  if (o_.duration_s > 0 && seconds >= o_.duration_s) return false;
  fps_.frame_at(now);

  const LocalTime seen = local_now() + Nanoseconds(latency_.ns());  // this display's clock, not server time
  const SpeechView view = state_.view(seen);
  const Shown shown = compose(view, seconds);
  const Frame& f = shown.frame;
  if (frame_log_) frame_log_->write(seen, view, f, f.timeline ? f.timeline->sample_rate() : 0, shown.flash);
  position_snapshots_.take(composer_, f, view, seconds);
  draw(shown);
  periodic_snapshots_.take(screen_, now, seconds);
  pacer_.wait();
  if (pacer_.found_no_vsync() && !said_no_vsync_) {
    said_no_vsync_ = true;
    log_.warn("presenting a frame does not wait for the screen's refresh, though the renderer says it does; "
              "frames are scheduled at 60 a second");
  }
  return true;
}

FrameLoop::Shown FrameLoop::compose(const SpeechView& view, double seconds) const {
  Shown s;
  s.frame = composer_.compose(view, seconds);
  s.flash = o_.calibrate && flash_rule_.lit(s.frame);
  // (the status goes into the window's title even where there is no font for the overlay)
  if (any_text() || keys_.shown().status) s.text = overlay_text(s.frame, view, fps_.fps());
  if (o_.calibrate) {
    char banner[120];
    std::snprintf(banner, sizeof banner, "calibration: display latency %.0f ms (Up/Down: %.0f ms)", latency_.ms(),
                  DisplayLatency::kStepMs);
    s.text.banner = banner;
  }
  return s;
}

void FrameLoop::draw(const Shown& shown) {
  const bool text = any_text();
  const ShownOverlays& on = keys_.shown();
  Screen::Overlay overlay;
  if (text || shown.flash)
    overlay = [&](SDL_Renderer* r, int w, int h) {
      if (shown.flash) CalibrationFlash::draw(r, w, h);
      if (text) overlay_->draw(r, w, h, shown.text, on.captions, on.lipreading, on.status);
    };
  // Lip reading keeps the head steady: the mouth stays where the viewer watches it.
  screen_.draw(on.lipreading ? life::steadied(shown.frame.pose) : shown.frame.pose, overlay);
  if (on.status) screen_.set_title("avspeech  " + shown.text.status);
}

}  // namespace avspeech::display
