// The C interface (avspeech_engine.h) over DisplayEngine: one handle per display, holding the
// engine, the face painter and every string and image it has handed out. Every call catches
// what it throws and keeps the message for avs_engine_error().
#include "client/engine/avspeech_engine.h"

#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "client/core/frame_log_line.hpp"
#include "client/core/overlay_text.hpp"
#include "client/display/face_painter.hpp"
#include "client/engine/display_engine.hpp"
#include "client/engine/view_json.hpp"
#include "common/animation/face_text.hpp"

#ifdef __EMSCRIPTEN__
#include <emscripten/emscripten.h>
#define AVS_ENGINE_EXPORT EMSCRIPTEN_KEEPALIVE
#else
#define AVS_ENGINE_EXPORT __attribute__((visibility("default")))
#endif

using namespace avspeech;
using engine::DisplayEngine;

struct avs_engine {
  std::unique_ptr<DisplayEngine> engine;
  display::FaceLook look;
  std::unique_ptr<display::FacePainter> painter;  // absent while a photo face waits for its picture
  std::string error;
  double fps = 0;
  bool steady_head = false;
  // The frame last composed, and the instant it was composed for: the view owns the
  // timeline the frame points into, so both are kept together.
  std::optional<std::int64_t> framed_ns;
  SpeechView view;
  Frame frame;
  std::vector<std::uint8_t> pixels;
  int width = 0, height = 0;
  // What the calls returning strings hand out, one of each kind.
  std::string view_text, event_text, log_text, names_text, timeline_text, outcome_text;
};

namespace {

animation::FaceModel face_of(const engine::EngineConfig& config) {
  if (config.face_text) return {animation::face_parts_from_text(*config.face_text), "the engine config's face"};
#ifdef AVSPEECH_ENGINE_DEFAULT_FACE
  return animation::FaceModel::load_default();
#else
  throw std::invalid_argument("engine config: no \"face\" (this build has no default face)");
#endif
}

// Runs f on a working engine; false (and the error kept) when it throws or there is none.
template <typename F>
bool guarded(avs_engine* e, F&& f) {
  if (!e) return false;
  if (!e->engine) return false;  // created broken: its error says why
  try {
    e->error.clear();
    f(*e->engine);
    return true;
  } catch (const std::exception& x) {
    e->error = x.what();
    return false;
  }
}

const char* hand_out(std::string& slot, std::string text) {
  slot = std::move(text);
  return slot.c_str();
}

// The frame seen at `local_ns`, composed once per instant.
const Frame& frame_at(avs_engine& e, std::int64_t local_ns) {
  if (e.framed_ns != local_ns) {
    e.view = e.engine->view(local_from_ns(local_ns));
    e.frame = e.engine->composer().compose(e.view, static_cast<double>(local_ns) * 1e-9);
    e.framed_ns = local_ns;
  }
  return e.frame;
}

const std::uint8_t* paint(avs_engine& e, const animation::Pose& pose, int width, int height) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw std::invalid_argument("an image of " + std::to_string(width) + " x " + std::to_string(height) + " pixels");
  if (width != e.width || height != e.height) {
    e.width = width;
    e.height = height;
    e.pixels.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4, 0);
  }
  if (!e.painter) throw std::runtime_error("the photo face's picture has not been given (avs_engine_photo)");
  // Nothing but the painter writes the pixels, so it only paints again what can have changed.
  e.painter->paint_over_last({e.pixels.data(), width * 4, width, height}, pose);
  return e.pixels.data();
}

}  // namespace

extern "C" {

AVS_ENGINE_EXPORT avs_engine* avs_engine_create(const char* config_json) {
  auto* e = new avs_engine;
  try {
    const engine::EngineConfig config = engine::parse_engine_config(config_json ? config_json : "");
    e->engine = std::make_unique<DisplayEngine>(face_of(config), config);
    e->look = display::look_of(e->engine->face());
    // A photo face's picture comes apart (avs_engine_photo) unless its file is at hand.
    std::error_code no_file;
    if (!e->look.photo || std::filesystem::is_regular_file(e->look.photo->image_file, no_file))
      e->painter = std::make_unique<display::FacePainter>(e->look);
  } catch (const std::exception& x) {
    e->engine.reset();
    e->error = x.what();
  }
  return e;
}

AVS_ENGINE_EXPORT void avs_engine_destroy(avs_engine* e) { delete e; }

AVS_ENGINE_EXPORT int avs_engine_photo(avs_engine* e, const uint8_t* bytes, size_t length) {
  return guarded(e, [&](DisplayEngine&) {
    if (!e->look.photo) throw std::invalid_argument("this face is not a photo face");
    auto photo = std::make_shared<display::PhotoLook>(*e->look.photo);
    photo->image = std::make_shared<const display::RgbaImage>(display::decode_image({bytes, length}));
    e->look.photo = std::move(photo);
    e->painter = std::make_unique<display::FacePainter>(e->look);
  }) ? 1 : 0;
}

AVS_ENGINE_EXPORT const char* avs_engine_error(const avs_engine* e) { return e ? e->error.c_str() : "no engine"; }

AVS_ENGINE_EXPORT void avs_engine_connected(avs_engine* e, int64_t local_ns) {
  if (guarded(e, [&](DisplayEngine& d) { d.connected(local_ns); })) e->framed_ns.reset();
}

AVS_ENGINE_EXPORT void avs_engine_disconnected(avs_engine* e, int64_t local_ns) {
  if (guarded(e, [&](DisplayEngine& d) { d.disconnected(local_ns); })) e->framed_ns.reset();
}

AVS_ENGINE_EXPORT int avs_engine_receive(avs_engine* e, const char* bytes, size_t length, int64_t received_local_ns) {
  const bool ok = guarded(e, [&](DisplayEngine& d) {
    if (!bytes && length) throw std::invalid_argument("no bytes");
    d.receive(std::string_view(bytes ? bytes : "", length), received_local_ns);
  });
  if (e) e->framed_ns.reset();  // what a frame shows may have changed
  return ok ? 0 : -1;
}

AVS_ENGINE_EXPORT size_t avs_engine_take_outgoing(avs_engine* e, int64_t now_local_ns, char* buffer, size_t capacity) {
  size_t length = 0;
  guarded(e, [&](DisplayEngine& d) {
    // A message too long for the buffer stays next, for a call with a larger one.
    const std::string* next = d.peek_outgoing(now_local_ns);
    if (!next) return;
    length = next->size();
    if (length > capacity || !buffer) return;
    std::memcpy(buffer, next->data(), length);
    d.pop_outgoing();
  });
  return length;
}

AVS_ENGINE_EXPORT int64_t avs_engine_next_wake_ns(const avs_engine* e) {
  if (!e || !e->engine) return std::numeric_limits<int64_t>::max();
  return e->engine->next_wake_ns();
}

AVS_ENGINE_EXPORT uint64_t avs_engine_request(avs_engine* e, const char* request_json) {
  uint64_t id = 0;
  guarded(e, [&](DisplayEngine& d) {
    id = d.request(DisplayEngine::parse(request_json ? request_json : ""));
  });
  return id;
}

AVS_ENGINE_EXPORT const char* avs_engine_next_event(avs_engine* e) {
  std::string text;
  guarded(e, [&](DisplayEngine& d) {
    if (auto news = d.next_event()) text = news->dump();
  });
  return e ? hand_out(e->event_text, std::move(text)) : "";
}

AVS_ENGINE_EXPORT void avs_engine_set_frame_rate(avs_engine* e, double fps) {
  if (e) e->fps = fps;
}

AVS_ENGINE_EXPORT const char* avs_engine_view_json(avs_engine* e, int64_t local_ns) {
  std::string text;
  guarded(e, [&](DisplayEngine& d) {
    const Frame& f = frame_at(*e, local_ns);
    text = engine::view_json(e->view, f, display::overlay_text(f, e->view, e->fps), d.sample_rate()).dump();
  });
  return e ? hand_out(e->view_text, std::move(text)) : "";
}

AVS_ENGINE_EXPORT const char* avs_engine_view_at_server_json(avs_engine* e, int64_t server_ns) {
  std::string text;
  guarded(e, [&](DisplayEngine& d) {
    const SpeechView view = d.heard_at(from_ns(server_ns));
    const Frame f = d.composer().compose(view, static_cast<double>(server_ns) * 1e-9);  // the life runs on that time
    text = engine::view_json(view, f, display::overlay_text(f, view, e->fps), d.sample_rate()).dump();
  });
  return e ? hand_out(e->view_text, std::move(text)) : "";
}

AVS_ENGINE_EXPORT const uint8_t* avs_engine_frame(avs_engine* e, int64_t local_ns, int width, int height) {
  const std::uint8_t* pixels = nullptr;
  guarded(e, [&](DisplayEngine&) {
    const animation::Pose& pose = frame_at(*e, local_ns).pose;
    pixels = paint(*e, e->steady_head ? life::steadied(pose) : pose, width, height);
  });
  return pixels;
}

AVS_ENGINE_EXPORT void avs_engine_set_steady_head(avs_engine* e, int steady) {
  if (e) e->steady_head = steady != 0;
}

AVS_ENGINE_EXPORT const uint8_t* avs_engine_paint_pose(avs_engine* e, const double* pose, size_t count, int width,
                                                       int height) {
  const std::uint8_t* pixels = nullptr;
  guarded(e, [&](DisplayEngine&) {
    if (!pose || count != animation::kPoseParamCount)
      throw std::invalid_argument("a pose is " + std::to_string(animation::kPoseParamCount) + " values");
    animation::Pose p;
    for (const auto param : animation::all_params()) p[param] = pose[static_cast<std::size_t>(param)];
    pixels = paint(*e, p, width, height);
  });
  return pixels;
}

AVS_ENGINE_EXPORT const char* avs_engine_pose_names(avs_engine* e) {
  return e ? hand_out(e->names_text, engine::pose_names_json().dump()) : "[]";
}

AVS_ENGINE_EXPORT const char* avs_engine_frame_log_line(avs_engine* e, int64_t local_ns) {
  std::string line;
  guarded(e, [&](DisplayEngine& d) {
    const Frame& f = frame_at(*e, local_ns);
    line = frame_log_line(local_from_ns(local_ns), e->view, f, f.timeline ? f.timeline->sample_rate() : d.sample_rate(),
                          false);
  });
  return e ? hand_out(e->log_text, std::move(line)) : "";
}

AVS_ENGINE_EXPORT const char* avs_engine_last_chunk_outcome(const avs_engine* e) {
  if (!e || !e->engine) return "";
  const auto outcome = e->engine->last_chunk_outcome();
  return outcome ? engine::outcome_name(*outcome) : "";
}

AVS_ENGINE_EXPORT const char* avs_engine_timeline_json(avs_engine* e, uint64_t utterance) {
  std::string text = "null";
  guarded(e, [&](DisplayEngine& d) {
    if (const auto t = d.model().timeline(utterance)) text = engine::timeline_json(*t).dump();
  });
  return e ? hand_out(e->timeline_text, std::move(text)) : "null";
}

}  // extern "C"
