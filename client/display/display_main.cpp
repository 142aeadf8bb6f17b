// avspeech-display: a talking face that follows avspeechd's speech on every frame. Each
// frame asks what will be heard at the instant it is seen and draws that; nothing is
// queued or accumulated, so a late frame is simply a correct frame drawn late.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <random>
#include <thread>

#include <SDL.h>

#include "client/display/calibration_flash.hpp"
#include "client/display/display_options.hpp"
#include "client/display/face_renderer.hpp"
#include "client/display/renderer_face.hpp"
#include "client/display/frame_composer.hpp"
#include "client/display/frame_log.hpp"
#include "client/display/sdl.hpp"
#include "client/display/server_link.hpp"
#include "client/display/text_overlay.hpp"
#include "common/data_files.hpp"

namespace {

using namespace avspeech;
using Clock = std::chrono::steady_clock;

// Where frames go: a window, or (headless) an offscreen surface.
class Screen {
 public:
  Screen(const DisplayOptions& o, const display::FaceLook& look, Logger& log) : headless_(o.headless) {
    if (headless_) {
      offscreen_ = std::make_unique<display::OffscreenFace>(o.width, o.height, look);
      log.info("headless: drawing offscreen with the software renderer, " + std::to_string(o.width) + "x" +
               std::to_string(o.height));
      return;
    }
    video_ = std::make_unique<sdl::Context>(SDL_INIT_VIDEO);
    Uint32 flags = SDL_WINDOW_RESIZABLE | SDL_WINDOW_ALLOW_HIGHDPI;
    if (o.fullscreen) flags |= SDL_WINDOW_FULLSCREEN_DESKTOP;
    window_ = sdl::create_window("avspeech", o.width, o.height, flags);
    renderer_ = sdl::create_renderer(window_.get(), SDL_RENDERER_ACCELERATED | (o.fps == 0 ? SDL_RENDERER_PRESENTVSYNC : 0));
    face_ = std::make_unique<display::RendererFace>(renderer_.get(), look);
    if (o.fullscreen) {
      SDL_ShowCursor(SDL_DISABLE);
      SDL_DisableScreenSaver();
    }
  }
  bool headless() const { return headless_; }

  using Overlay = std::function<void(SDL_Renderer*, int, int)>;
  void draw(const animation::Pose& pose, const Overlay& overlay) {
    if (headless_) return offscreen_->render(pose, overlay);
    int w = 0, h = 0;
    SDL_GetRendererOutputSize(renderer_.get(), &w, &h);
    face_->draw(pose, w, h);
    if (overlay) overlay(renderer_.get(), w, h);
    SDL_RenderPresent(renderer_.get());
  }
  void save_png(const std::string& path) {
    if (headless_) offscreen_->save_png(path);
  }
  void toggle_fullscreen() {
    if (!window_) return;
    const bool full = SDL_GetWindowFlags(window_.get()) & SDL_WINDOW_FULLSCREEN_DESKTOP;
    SDL_SetWindowFullscreen(window_.get(), full ? 0 : SDL_WINDOW_FULLSCREEN_DESKTOP);
    SDL_ShowCursor(full ? SDL_ENABLE : SDL_DISABLE);
  }
  void set_title(const std::string& title) {
    if (window_) SDL_SetWindowTitle(window_.get(), title.c_str());
  }

 private:
  bool headless_;
  std::unique_ptr<sdl::Context> video_;
  sdl::WindowPtr window_;
  sdl::RendererPtr renderer_;
  std::unique_ptr<display::RendererFace> face_;  // goes before its renderer
  std::unique_ptr<display::OffscreenFace> offscreen_;
};

// Snapshots: the frame for an exact audio position of the current utterance, drawn from the
// same pure function as every frame, once the utterance has reached that position.
class Snapshots {
 public:
  Snapshots(std::vector<Snapshot> wanted, int width, int height, display::FaceLook look)
      : wanted_(std::move(wanted)), width_(width), height_(height), look_(look) {}
  void check(const FrameComposer& composer, const Frame& frame, const SpeechView& view, double local_seconds) {
    if (!frame.timeline || frame.utterance == 0) return;
    for (auto it = wanted_.begin(); it != wanted_.end();) {
      const SampleIndex at = ms_to_samples(it->audio_ms, frame.timeline->sample_rate());
      if (frame.position < at) {
        ++it;
        continue;
      }
      const Frame shot = composer.compose_at(frame.timeline, at, emotion_of(view.expression), local_seconds);
      if (!offscreen_) offscreen_ = std::make_unique<display::OffscreenFace>(width_, height_, look_);
      offscreen_->render(shot.pose);
      offscreen_->save_png(it->path);
      it = wanted_.erase(it);
    }
  }

 private:
  std::vector<Snapshot> wanted_;
  int width_, height_;
  display::FaceLook look_;
  std::unique_ptr<display::OffscreenFace> offscreen_;
};

std::unique_ptr<display::TextOverlay> open_overlay(const std::string& font, Logger& log) {
  try {
    return std::make_unique<display::TextOverlay>(font);
  } catch (const std::exception& e) {
    log.warn(std::string("no captions or status line: ") + e.what());
    return nullptr;
  }
}

int run(const DisplayOptions& o, Logger& log) {
  const auto face_path = o.face.empty() ? find_data_file("faces/default.json", o.data_dir) : std::filesystem::path(o.face);
  const animation::FaceModel face = animation::FaceModel::load(face_path);
  const auto motion = animation::make_motion_model(o.motion, face);
  const ExpressionLayer expression;
  const FrameComposer composer(*motion, expression);
  SpeechState state;
  ServerLink link({.server = o.server,
                   .token = o.token,
                   .name = o.name,
                   .calibration_clicks = o.calibrate ? o.calibration_clicks : 0u,
                   .calibration_interval = std::chrono::milliseconds(o.calibration_interval_ms)},
                  state, log);
  Screen screen(o, display::look_of(face), log);
  std::unique_ptr<FrameLog> frame_log = o.frame_log.empty() ? nullptr : std::make_unique<FrameLog>(o.frame_log);
  Snapshots snapshots(o.snapshots, o.width, o.height, display::look_of(face));
  if (!o.snapshot_every.empty()) std::filesystem::create_directories(o.snapshot_every);

  std::mt19937 random(o.seed ? o.seed : std::random_device{}());
  std::uniform_int_distribution<int> stall_ms(28, 117);
  const auto start = Clock::now();
  const auto frame_period = std::chrono::nanoseconds(o.fps > 0 ? 1'000'000'000 / o.fps : 16'666'667);
  // Up/Down change it in calibration mode.
  double latency_ms = o.display_latency_ms >= 0 ? o.display_latency_ms : static_cast<double>(frame_period.count()) / 1e6;
  const display::CalibrationFlash flash_rule(std::chrono::nanoseconds(std::llround(o.flash_ms * 1e6)));
  if (o.calibrate)
    log.info(std::string("calibration mode: the screen flashes white on each click; ") +
             (o.token.empty() ? "waiting for clicks from `avspeech calibrate`"
                              : "asking the server for clicks") +
             "; Up/Down change the display latency by 5 ms");
  auto next_frame = start;
  auto next_periodic_png = start;
  double fps = 0;
  auto last_frame = start;
  bool running = true, show_status = o.status, show_captions = o.captions, show_lipreading = o.lipreading;
  const auto overlay = open_overlay(o.font, log);
  while (running) {
    if (!screen.headless()) {
      SDL_Event e;
      while (SDL_PollEvent(&e)) {
        if (e.type == SDL_QUIT) running = false;
        if (e.type == SDL_KEYDOWN) {
          switch (e.key.keysym.sym) {
            case SDLK_ESCAPE:
            case SDLK_q: running = false; break;
            case SDLK_f: screen.toggle_fullscreen(); break;
            case SDLK_s: show_status = !show_status; break;
            case SDLK_c: show_captions = !show_captions; break;
            case SDLK_l: show_lipreading = !show_lipreading; break;
            case SDLK_UP:
            case SDLK_DOWN:
              if (!o.calibrate) break;
              latency_ms = std::max(0.0, std::round(latency_ms) + (e.key.keysym.sym == SDLK_UP ? 5 : -5));
              log.info("display latency " + std::to_string(std::lround(latency_ms)) +
                       " ms; to keep it, put `display-latency-ms = " + std::to_string(std::lround(latency_ms)) +
                       "` in the display's config file");
              break;
            default: break;
          }
        }
      }
    }
    const auto now = Clock::now();
    const double seconds = std::chrono::duration<double>(now - start).count();
    if (o.duration_s > 0 && seconds >= o.duration_s) break;
    fps = 0.9 * fps + 0.1 * (1.0 / std::max(1e-6, std::chrono::duration<double>(now - last_frame).count()));
    last_frame = now;

    // The instant this frame will be seen: now plus the display's latency.
    const std::int64_t seen_local = to_ns(server_now()) + std::llround(latency_ms * 1e6);
    animation::Pose pose;
    display::OverlayText text;
    bool flash = false;
    const bool any_text = overlay && (show_status || show_captions || show_lipreading || o.calibrate);
    state.view(seen_local, [&](const SpeechView& view) {
      const Frame frame = composer.compose(view, seconds);
      pose = frame.pose;
      flash = o.calibrate && flash_rule.lit(frame);
      if (frame_log)
        frame_log->write(seen_local, view, frame, frame.timeline ? frame.timeline->sample_rate() : 0, flash);
      snapshots.check(composer, frame, view, seconds);
      if (any_text || show_status) text = display::overlay_text(frame, view, fps);
    });
    if (o.calibrate) {
      char banner[120];
      std::snprintf(banner, sizeof banner, "calibration: display latency %.0f ms (Up/Down: 5 ms)", latency_ms);
      text.banner = banner;
    }
    screen.draw(pose, any_text || flash ? Screen::Overlay([&](SDL_Renderer* r, int w, int h) {
                  if (flash) display::CalibrationFlash::draw(r, w, h);
                  if (any_text) overlay->draw(r, w, h, text, show_captions, show_lipreading, show_status);
                })
                                        : Screen::Overlay());
    if (show_status) screen.set_title("avspeech  " + text.status);
    if (!o.snapshot_every.empty() && now >= next_periodic_png) {
      screen.save_png(o.snapshot_every + "/frame-" + std::to_string(static_cast<int>(seconds)) + ".png");
      next_periodic_png = now + std::chrono::seconds(2);
    }

    if (o.simulate_stalls) std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms(random)));
    if (o.fps > 0) {
      next_frame += frame_period;
      if (next_frame < Clock::now()) next_frame = Clock::now();  // late: carry on, never catch up
      std::this_thread::sleep_until(next_frame);
    } else if (screen.headless()) {
      std::this_thread::yield();
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  avspeech::DisplayOptions options;
  int status = 0;
  if (!avspeech::parse_display_options(argc, argv, options, status)) return status;
  avspeech::Logger log("avspeech-display", avspeech::parse_log_level(options.log_level).value_or(avspeech::LogLevel::info));
  try {
    return run(options, log);
  } catch (const std::exception& e) {
    log.error(e.what());
    return 1;
  }
}
