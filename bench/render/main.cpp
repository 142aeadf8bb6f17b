// avspeech_render_bench: how long one frame of the face takes, headless. For each output size
// and each motion model it walks through a fixed timeline at 60 fps and times, per frame,
// (a) composing the frame (motion model, expression and the face's life: FrameComposer::compose_at)
// and (b) drawing it (OffscreenFace::render); and once more with the face's life off ("-still").
// Then the photo face (faces/photo.json) with the coarticulation model ("photo"). Issue 5's
// target: p50 render <= 2 ms at 640x480; issue 23's for the photo face: p50 <= 2 ms at 640x480
// and <= 5 ms at 1920x1080.
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/render/render_options.hpp"
#include "bench/support/clocks.hpp"
#include "bench/support/machine.hpp"
#include "bench/support/statistics.hpp"
#include "client/display/face_renderer.hpp"
#include "client/core/frame_composer.hpp"
#include "common/animation/face_model.hpp"
#include "common/animation/motion_model.hpp"
#include "common/data_files.hpp"
#include "common/json_line.hpp"
#include "common/proto_json.hpp"
#include "common/timeline_proto.hpp"

namespace {

using namespace avspeech;
using bench::Summary;

constexpr double kTargetP50Ms = 2.0;
constexpr double kPhotoTargetP50Ms = 2.0, kPhotoLargeTargetP50Ms = 5.0;  // at 640x480 and 1920x1080
constexpr int kTargetWidth = 640, kTargetHeight = 480;
constexpr double kFps = 60;

const char* kUsage =
    "usage: avspeech_render_bench [--frames N] [--sizes 640x480,1920x1080] [--json FILE]\n"
    "                             [--data-dir DIR] [--timeline TIMELINE.json]\n"
    "Prints the time per frame (p50, p99, max) of composing the pose and of drawing the face\n"
    "headless, for each size and motion model.\n";


struct Row {
  int width = 0, height = 0;
  std::string motion;
  Summary compose_ms, render_ms;
  Summary render_cpu_ms;  // this process's CPU time: what other load on the machine leaves out
};

double ms_since(std::int64_t start_ns) { return static_cast<double>(bench::wall_ns() - start_ns) / 1e6; }

Row measure(int width, int height, const animation::MotionModel& motion, const display::FaceLook& look,
            const UtteranceTimeline& timeline, int frames, bool still) {
  const FrameComposer composer(motion, life::LifeLayer(still));
  display::OffscreenFace face(width, height, look);
  const SampleIndex end = timeline.covered_end();
  auto position = [&](int k) {
    return static_cast<SampleIndex>(static_cast<double>(k) / kFps * timeline.sample_rate()) % std::max<SampleIndex>(end, 1);
  };
  face.render(composer.compose_at(&timeline, position(0), {}, 0).pose);  // caches and textures made
  std::vector<double> compose_ms, render_ms, render_cpu_ms;
  compose_ms.reserve(frames);
  render_ms.reserve(frames);
  render_cpu_ms.reserve(frames);
  for (int k = 0; k < frames; ++k) {
    const double local_seconds = k / kFps;  // drives the face's life
    const std::int64_t t0 = bench::wall_ns();
    const Frame frame = composer.compose_at(&timeline, position(k), {}, local_seconds);
    compose_ms.push_back(ms_since(t0));
    const std::int64_t cpu1 = bench::process_cpu_ns();
    const std::int64_t t1 = bench::wall_ns();
    face.render(frame.pose);
    render_ms.push_back(ms_since(t1));
    render_cpu_ms.push_back(static_cast<double>(bench::process_cpu_ns() - cpu1) / 1e6);
  }
  return {width,
          height,
          std::string(motion.name()) + (still ? "-still" : ""),
          bench::summarize(compose_ms),
          bench::summarize(render_ms),
          bench::summarize(render_cpu_ms)};
}

std::string size_name(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

int main(int argc, char** argv) {
  bench::RenderOptions options;
  const std::string error = bench::parse_render_options({argv + 1, argv + argc}, options);
  if (!error.empty()) {
    std::cerr << "avspeech_render_bench: " << error << "\n" << kUsage;
    return 2;
  }
  try {
    const auto face_model = animation::FaceModel::load(find_data_file("faces/default.json", options.data_dir));
    const display::FaceLook look = display::look_of(face_model);
    const std::string timeline_path =
        options.timeline_path.empty() ? std::string(AVSPEECH_RENDER_BENCH_TIMELINE) : options.timeline_path;
    const UtteranceTimeline timeline = read_timeline_file(timeline_path);
    const double seconds = static_cast<double>(timeline.covered_end()) / timeline.sample_rate();
    display::OffscreenFace probe(kTargetWidth, kTargetHeight, look);
    probe.render({});
    const std::string antialiasing = probe.renderer().antialiasing_method();
    const bench::Machine machine = bench::describe_machine();

    std::vector<Row> rows;
    for (const auto& [w, h] : options.sizes) {
      for (const auto name : animation::kMotionModelNames) {
        std::cerr << "  " << size_name(w, h) << " " << name << " ...\n";
        const auto motion = animation::make_motion_model(name, face_model);
        rows.push_back(measure(w, h, *motion, look, timeline, options.frames, false));
      }
      // The face's life off (--still): the head and eyes straight ahead, the drawing's cost before it moved.
      std::cerr << "  " << size_name(w, h) << " coarticulation, still ...\n";
      const auto still = animation::make_motion_model("coarticulation", face_model);
      rows.push_back(measure(w, h, *still, look, timeline, options.frames, true));
    }
    // The photo face, with the coarticulation model and its life on.
    const auto photo_model = animation::FaceModel::load(animation::FaceModel::find("photo", options.data_dir), options.data_dir);
    const display::FaceLook photo_look = display::look_of(photo_model);
    for (const auto& [w, h] : options.sizes) {
      std::cerr << "  " << size_name(w, h) << " photo face, coarticulation ...\n";
      const auto motion = animation::make_motion_model("coarticulation", photo_model);
      Row row = measure(w, h, *motion, photo_look, timeline, options.frames, false);
      row.motion = "photo";
      rows.push_back(row);
    }

    // the target: every motion mode's p50 at 640x480
    bool measured_target = false;
    double worst_p50 = 0;
    for (const auto& r : rows) {
      if (r.width != kTargetWidth || r.height != kTargetHeight || r.motion == "photo") continue;
      measured_target = true;
      worst_p50 = std::max(worst_p50, r.render_ms.p50);
    }
    const bool met = measured_target && worst_p50 <= kTargetP50Ms;
    // the photo face's targets
    std::string photo_targets;
    bool photo_met = true;
    for (const auto& r : rows) {
      if (r.motion != "photo") continue;
      const bool large = r.width >= 1920;
      const double limit = large ? kPhotoLargeTargetP50Ms : kPhotoTargetP50Ms;
      if (!large && (r.width != kTargetWidth || r.height != kTargetHeight)) continue;
      std::ostringstream t;
      t << std::fixed << std::setprecision(3) << "target: photo face render p50 <= " << limit << " ms at "
        << size_name(r.width, r.height) << ": " << (r.render_ms.p50 <= limit ? "met" : "MISSED") << " (p50 "
        << r.render_ms.p50 << " ms)\n";
      photo_targets += t.str();
      photo_met = photo_met && r.render_ms.p50 <= limit;
    }

    std::ostringstream o;
    o << std::fixed << std::setprecision(3);
    o << "avspeech_render_bench  " << machine.date << "\n";
    o << "machine: " << machine.cpu_model << ", nproc " << machine.nproc << ", build " << AVSPEECH_BENCH_BUILD_TYPE
      << ", load average " << bench::load_average() << "\n";
    o << "drawing: OffscreenFace (SDL software renderer surface), anti-aliasing: " << antialiasing << "\n";
    o << "timeline: " << timeline_path << " (" << std::setprecision(2) << seconds << " s), " << options.frames
      << " frames at 60 fps per row, wrapping around\n"
      << std::setprecision(3);
    o << "\n  size        motion          compose ms p50 / p99 / max     render ms p50 / p99 / max    render CPU ms p50\n";
    for (const auto& r : rows) {
      o << "  " << std::left << std::setw(11) << size_name(r.width, r.height) << " " << std::setw(15) << r.motion
        << std::right << " " << std::setw(8) << r.compose_ms.p50 << " " << std::setw(8) << r.compose_ms.p99 << " "
        << std::setw(8) << r.compose_ms.max << "      " << std::setw(8) << r.render_ms.p50 << " " << std::setw(8)
        << r.render_ms.p99 << " " << std::setw(8) << r.render_ms.max << "    " << std::setw(8) << r.render_cpu_ms.p50
        << "\n";
    }
    o << "\ntarget: render p50 <= " << kTargetP50Ms << " ms at " << size_name(kTargetWidth, kTargetHeight) << ": ";
    if (measured_target)
      o << (met ? "met" : "MISSED") << " (worst motion mode p50 " << worst_p50 << " ms)\n";
    else
      o << "not measured (" << size_name(kTargetWidth, kTargetHeight) << " not in --sizes)\n";
    o << photo_targets;
    std::cout << o.str();

    if (!options.json_path.empty()) {
      std::string results = "[";
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        if (i) results += ",";
        results += JsonLine()
                       .add("width", r.width)
                       .add("height", r.height)
                       .add("motion", r.motion)
                       .add_raw("compose_ms", bench::summary_json(r.compose_ms))
                       .add_raw("render_ms", bench::summary_json(r.render_ms))
                       .add_raw("render_cpu_ms", bench::summary_json(r.render_cpu_ms))
                       .str();
      }
      results += "]";
      const std::string json =
          JsonLine()
              .add("bench", "render")
              .add("date", machine.date)
              .add_raw("machine", JsonLine()
                                      .add("nproc", static_cast<std::int64_t>(machine.nproc))
                                      .add("cpu_model", machine.cpu_model)
                                      .add("build_type", AVSPEECH_BENCH_BUILD_TYPE)
                                      .add("load_average", bench::load_average())
                                      .str())
              .add("antialiasing", antialiasing)
              .add("timeline", timeline_path)
              .add("timeline_seconds", seconds)
              .add("frames", options.frames)
              .add_raw("results", results)
              .add_raw("target", JsonLine()
                                     .add("what", "render p50 at 640x480, worst motion mode")
                                     .add("p50_ms_max", kTargetP50Ms)
                                     .add("measured", measured_target)
                                     .add("worst_p50_ms", worst_p50)
                                     .add("met", met)
                                     .str())
              .add_raw("photo_target", JsonLine()
                                           .add("what", "photo face render p50: <= 2 ms at 640x480, <= 5 ms at 1920x1080")
                                           .add("met", photo_met)
                                           .str())
              .str();
      std::ofstream file(options.json_path);
      file << json << "\n";
      if (!file) {
        std::cerr << "avspeech_render_bench: cannot write " << options.json_path << "\n";
        return 1;
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "avspeech_render_bench: " << e.what() << "\n";
    return 1;
  }
}
