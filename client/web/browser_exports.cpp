// The C interface the page's JavaScript calls (through emscripten's cwrap): one handle per
// display, numbers as doubles (JavaScript's numbers: nanosecond times stay exact up to 2^53
// ns, 104 days of the server's clock, and within a few ns after that), strings as UTF-8.
// Every call catches what it throws and keeps the message for avs_error(), so a bad message
// never takes the page down.
#include <algorithm>
#include <cmath>
#include <string>

#ifdef __EMSCRIPTEN__
#include <emscripten/emscripten.h>
#define AVS_EXPORT extern "C" EMSCRIPTEN_KEEPALIVE
#else
#define AVS_EXPORT extern "C"
#endif

#include "client/core/frame_log_line.hpp"
#include "client/core/overlay_text.hpp"
#include "client/web/browser_display.hpp"
#include "client/web/wire_names.hpp"

using namespace avspeech;

namespace {

struct Handle {
  std::unique_ptr<web::BrowserDisplay> display;
  std::string error;
  std::string text;  // the last string handed out (valid until the next call that hands one out)
};

std::int64_t whole(double v) { return static_cast<std::int64_t>(std::llround(v)); }

template <typename F>
bool guarded(Handle* h, F&& f) {
  if (!h || !h->display) return false;
  try {
    f(*h->display);
    return true;
  } catch (const std::exception& e) {
    h->error = e.what();
    return false;
  }
}

const char* hand_out(Handle* h, std::string text) {
  h->text = std::move(text);
  return h->text.c_str();
}

}  // namespace

AVS_EXPORT Handle* avs_create(const char* face_text, const char* motion) {
  auto* h = new Handle;
  try {
    h->display = std::make_unique<web::BrowserDisplay>(face_text, motion);
  } catch (const std::exception& e) {
    h->error = e.what();
  }
  return h;
}

AVS_EXPORT void avs_destroy(Handle* h) { delete h; }
AVS_EXPORT int avs_ok(Handle* h) { return h && h->display ? 1 : 0; }
AVS_EXPORT const char* avs_error(Handle* h) { return h ? h->error.c_str() : "no display"; }

// 0 connecting, 1 connected, 2 disconnected
AVS_EXPORT void avs_connection(Handle* h, int state) {
  guarded(h, [&](web::BrowserDisplay& d) {
    if (state == 1) d.model().on_connected();
    else if (state == 2) d.model().on_disconnected();
    else d.model().on_connecting();
  });
}

AVS_EXPORT void avs_clock_sample(Handle* h, double t1, double t2, double t3, double t4) {
  guarded(h, [&](web::BrowserDisplay& d) { d.model().add_clock_sample({whole(t1), whole(t2), whole(t3), whole(t4)}); });
}

AVS_EXPORT double avs_next_clock_interval_ms(Handle* h) {
  double ms = 1000;
  guarded(h, [&](web::BrowserDisplay& d) {
    ms = std::chrono::duration<double, std::milli>(d.model().next_clock_interval()).count();
  });
  return ms;
}

// `state`, `reason`: the protocol's enum names as its JSON gives them.
AVS_EXPORT int avs_anchor(Handle* h, double server_ns, double utterance, double position, double rate_millihertz,
                          const char* state, const char* reason) {
  return guarded(h, [&](web::BrowserDisplay& d) {
    AudioAnchor a;
    a.server_time = from_ns(whole(server_ns));
    a.utterance = static_cast<UtteranceId>(whole(utterance));
    a.position = whole(position);
    a.rate_millihertz = whole(rate_millihertz);
    a.state = web::playback_state_from_wire(state);
    a.reason = web::anchor_reason_from_wire(reason);
    d.model().add_anchor(a);
  });
}

AVS_EXPORT void avs_chunk_begin(Handle* h, double begin, double end, int final) {
  guarded(h, [&](web::BrowserDisplay& d) { d.begin_chunk(whole(begin), whole(end), final != 0); });
}

AVS_EXPORT void avs_chunk_phoneme(Handle* h, const char* ipa, double start, double duration, double closure) {
  guarded(h, [&](web::BrowserDisplay& d) {
    d.staged_chunk().phonemes.push_back({ipa, whole(start), whole(duration), whole(closure)});
  });
}

AVS_EXPORT int avs_chunk_viseme(Handle* h, const char* viseme, double start, double duration, double phoneme) {
  return guarded(h, [&](web::BrowserDisplay& d) {
    const auto v = viseme_from_name(viseme);
    if (!v) throw std::invalid_argument(std::string("unknown viseme ") + viseme);
    d.staged_chunk().visemes.push_back({*v, whole(start), whole(duration), static_cast<std::uint32_t>(whole(phoneme))});
  });
}

AVS_EXPORT void avs_chunk_word(Handle* h, const char* text, double text_begin, double text_length, double start,
                               double duration) {
  guarded(h, [&](web::BrowserDisplay& d) {
    d.staged_chunk().words.push_back({text, static_cast<std::uint32_t>(whole(text_begin)),
                                      static_cast<std::uint32_t>(whole(text_length)), whole(start), whole(duration)});
  });
}

AVS_EXPORT void avs_chunk_sentence(Handle* h, double text_begin, double start, int question) {
  guarded(h, [&](web::BrowserDisplay& d) {
    d.staged_chunk().sentences.push_back({static_cast<std::uint32_t>(whole(text_begin)), whole(start), question != 0});
  });
}

AVS_EXPORT void avs_chunk_mark(Handle* h, const char* name, double position) {
  guarded(h, [&](web::BrowserDisplay& d) { d.staged_chunk().marks.push_back({name, whole(position)}); });
}

// The chunk's ChunkOutcome (0 started, 1 extended, 2 repeated, 3 gap, 4 invalid), -1 on error.
AVS_EXPORT int avs_chunk_add(Handle* h, double utterance, int sample_rate) {
  int outcome = -1;
  guarded(h, [&](web::BrowserDisplay& d) {
    outcome = static_cast<int>(d.add_staged_chunk(static_cast<UtteranceId>(whole(utterance)), sample_rate));
  });
  return outcome;
}

// `emotion`: the protocol's Emotion name; `intensity`: 0..1.
AVS_EXPORT int avs_expression(Handle* h, const char* emotion, double intensity) {
  return guarded(h, [&](web::BrowserDisplay& d) {
    d.model().set_expression({web::expression_from_wire(emotion), std::clamp(intensity, 0.0, 1.0)});
  });
}

// The frame seen at `local_ns` (the page's clock), painted at width × height: a pointer to
// its RGBA pixels in the module's memory (0 when not painted or on error).
AVS_EXPORT const std::uint8_t* avs_frame(Handle* h, double local_ns, int width, int height) {
  const std::uint8_t* pixels = nullptr;
  guarded(h, [&](web::BrowserDisplay& d) {
    d.frame_at(local_from_ns(whole(local_ns)), width, height);
    if (width > 0 && height > 0) pixels = d.pixels().data();
  });
  return pixels;
}

// The last frame as one line of --frame-log (the same fields).
AVS_EXPORT const char* avs_frame_log_line(Handle* h, double local_ns, int sample_rate) {
  std::string line;
  guarded(h, [&](web::BrowserDisplay& d) {
    line = frame_log_line(local_from_ns(whole(local_ns)), d.view(), d.frame(), sample_rate, false);
  });
  return h ? hand_out(h, std::move(line)) : "";
}

// What the overlays say for the last frame, as lines: caption before, word, after, phoneme,
// viseme, status.
AVS_EXPORT const char* avs_overlay_text(Handle* h, double fps) {
  std::string text;
  guarded(h, [&](web::BrowserDisplay& d) {
    const display::OverlayText t = display::overlay_text(d.frame(), d.view(), fps);
    std::string before, word, after;
    for (const auto& run : t.caption) (run.highlighted ? word : word.empty() ? before : after) += run.text;
    text = before + "\n" + word + "\n" + after + "\n" + t.phoneme + "\n" + t.viseme + "\n" + t.status;
  });
  return h ? hand_out(h, std::move(text)) : "";
}

AVS_EXPORT int avs_clock_ready(Handle* h) { return h && h->display && h->display->view().clock_ready ? 1 : 0; }
AVS_EXPORT double avs_pose(Handle* h, int param) {
  if (!h || !h->display || param < 0 || param >= static_cast<int>(animation::kPoseParamCount)) return 0;
  return h->display->frame().pose[static_cast<animation::PoseParam>(param)];
}

// The face painted for the pose at `pose` (kPoseParamCount doubles, in PoseParam order) at
// width × height, with no speech: for comparing the browser's drawing with the native one.
AVS_EXPORT const std::uint8_t* avs_paint_pose(Handle* h, const double* pose, int width, int height) {
  const std::uint8_t* pixels = nullptr;
  guarded(h, [&](web::BrowserDisplay& d) {
    animation::Pose p;
    for (const auto param : animation::all_params()) p[param] = pose[static_cast<std::size_t>(param)];
    pixels = d.paint_pose(p, width, height).data();
  });
  return pixels;
}
